"""A sweep's numbers over seeds: per variant, each headline number
(``headline.headline_numbers``) as mean, standard deviation and 95 %
confidence interval (Student t, n - 1 degrees of freedom) over the seeds
that ran; ``sweep.json``, ``sweep.md`` and ``figures/sweep.png``."""

from __future__ import annotations

import json
import math
import pathlib

import numpy as np
from scipy import stats

from mns_drake.outputs.headline import headline_numbers
from mns_drake.persistence import write_atomically

# The numbers the figure draws, if the runs have them.
FIGURE_ROWS = ("segmentation F1, self view", "segmentation accuracy %, mean",
               "recall %, trained views", "recall %, views never trained",
               "recall % at noise 0.2, median")


def summary(values) -> dict:
    """mean, std (n - 1), ci95 (the half-width) and n of ``values``; std
    and ci95 are None for one value."""
    x = np.asarray(values, float)
    n = len(x)
    std = float(x.std(ddof=1)) if n > 1 else None
    ci = float(stats.t.ppf(0.975, n - 1) * std / math.sqrt(n)) if n > 1 \
        else None
    return {"mean": float(x.mean()), "std": std, "ci95": ci, "n": n,
            "values": x.tolist()}


def aggregate(runs, results: dict) -> dict:
    """``sweep.json``'s body from the planned runs and their results (run
    index -> the task's result)."""
    variants = {}
    for i, run in enumerate(runs):
        v = variants.setdefault(run.variant, {"runs": [], "numbers": {}})
        result = results.get(i, {"ok": False, "error": "not run"})
        entry = {"seed": run.seed, "folder": str(run.folder),
                 "ok": bool(result.get("ok")),
                 "skipped": bool(result.get("skipped"))}
        if not entry["ok"]:
            entry["error"] = result.get("error", "")
        v["runs"].append(entry)
    for _name, v in variants.items():
        columns = {}
        formats = {}
        for entry in v["runs"]:
            if not entry["ok"]:
                continue
            report = json.loads((pathlib.Path(entry["folder"])
                                 / "report.json").read_text())
            for row, (value, fmt) in headline_numbers(report).items():
                columns.setdefault(row, []).append(value)
                formats[row] = ".1f" if fmt == "d" else fmt
        v["numbers"] = {row: {**summary(values), "format": formats[row]}
                        for row, values in columns.items()}
    return {"variants": variants}


def summary_cell(s: dict) -> str:
    """A summary as a table cell: mean +/- ci95 (n)."""
    f = s["format"]
    if s["n"] < 2:
        return f"{format(s['mean'], f)} (n=1)"
    return f"{format(s['mean'], f)} +/- {format(s['ci95'], f)} (n={s['n']})"


def sweep_markdown(result: dict) -> str:
    variants = result["variants"]
    lines = ["# mns-drake sweep", "",
             "Mean over seeds +/- the 95 % confidence interval (Student t), "
             "n seeds that ran.", "",
             "| | " + " | ".join(variants) + " |",
             "|---|" + "---|" * len(variants)]
    rows = []
    for v in variants.values():
        rows += [r for r in v["numbers"] if r not in rows]
    for row in rows:
        lines.append(f"| {row} | " + " | ".join(
            summary_cell(v["numbers"][row]) if row in v["numbers"] else "-"
            for v in variants.values()) + " |")
    failed = [(name, e) for name, v in variants.items() for e in v["runs"]
              if not e["ok"]]
    if failed:
        lines += ["", "## Runs that failed", "",
                  "| variant | seed | error |", "|---|---|---|"]
        lines += [f"| {name} | {e['seed']} | {e['error']} |"
                  for name, e in failed]
    return "\n".join(lines) + "\n"


def sweep_figure(path, result: dict) -> None:
    """The variants side by side, a panel a number, with 95 % intervals."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    variants = result["variants"]
    rows = [r for r in FIGURE_ROWS
            if any(r in v["numbers"] for v in variants.values())]
    if not rows:
        return
    fig, axes = plt.subplots(1, len(rows), figsize=(3.2 * len(rows), 3.2),
                             squeeze=False)
    for ax, row in zip(axes[0], rows):
        names = [n for n, v in variants.items() if row in v["numbers"]]
        s = [variants[n]["numbers"][row] for n in names]
        ax.bar(range(len(names)), [x["mean"] for x in s],
               yerr=[x["ci95"] or 0.0 for x in s],
               capsize=4, color="tab:blue")
        ax.set_xticks(range(len(names)), names, rotation=30, ha="right",
                      fontsize=8)
        ax.set_title(row, fontsize=8)
    fig.tight_layout()
    pathlib.Path(path).parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)


def write_sweep(out_dir, sweep_yaml: str, result: dict) -> None:
    out_dir = pathlib.Path(out_dir)
    body = {"schema": 1, "sweep": sweep_yaml, **result}
    write_atomically(out_dir / "sweep.json",
                     json.dumps(body, indent=1).encode())
    write_atomically(out_dir / "sweep.md", sweep_markdown(result).encode())
    sweep_figure(out_dir / "figures" / "sweep.png", result)
