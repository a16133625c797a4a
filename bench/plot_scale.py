"""How recall and cost grow with the repertoire: runs of repertoires of
different sizes side by side, a table and a figure.

    python bench/plot_scale.py RUN_DIR [RUN_DIR ...] [--figure PNG]

Each RUN_DIR is a finished ``mns-drake run`` (e.g. the default scenario
and ``scenarios/scale/48.yaml``, ``96.yaml`` laid over it). Prints a
Markdown table, one row per run in order of the primitives babbled: F5's
motor classes and nodes, STSa's visual classes, the self view's start /
end accuracy (Table 1), recall on the trained views and on those never
trained (right and wrong, % of trials), simulated and wall seconds and
wall seconds per simulated second; the cost per added primitive is the
slope of wall time against primitives between the smallest and largest
run. Wall time is only comparable between runs taken side by side on
one machine (docs/performance.md).
"""

from __future__ import annotations

import argparse
import json
import pathlib


def scale_row(report: dict) -> dict:
    """The table's numbers of one run's ``report.json``."""
    trained = [v for v in report["recall"]["per_view"].values()
               if v["trained"]]
    trials = sum(v["trials"] for v in trained)
    timing = report["timing"]
    self_view = report["segmentation"]["per_view"]["v0"]
    never = report["recall"].get("never_trained") or {}
    return {
        "primitives": report["f5"]["true_actions"],
        "motor_classes": report["f5"]["motor_classes"],
        "f5_nodes": report["f5"]["nodes"],
        "visual_classes": report["association"]["stsa"]["visual_classes"],
        "self_view_pct": (self_view["start_accuracy_pct"],
                          self_view["end_accuracy_pct"]),
        "trained_pct": 100.0 * sum(v["correct"] for v in trained) / trials,
        "trained_wrong_pct": 100.0 * sum(v["wrong"] for v in trained)
        / trials,
        "never_trained_pct": never.get("recall_pct"),
        "never_trained_wrong_pct": never.get("wrong_pct"),
        "sim_s": timing["sim_s"],
        "wall_s": timing["wall_s"],
    }


def table(rows: list) -> str:
    """The Markdown table of ``scale_row``s, with the cost per added
    primitive under it."""
    out = ["| primitives | F5 motor classes (nodes) | STSa visual classes "
           "| self view start / end % | trained views: right (wrong) % "
           "| never trained: right (wrong) % | simulated s | wall s "
           "| wall s per simulated s |", "|" + "---|" * 9]
    for r in rows:
        never = ("-" if r["never_trained_pct"] is None else
                 f"{r['never_trained_pct']:.1f} "
                 f"({r['never_trained_wrong_pct']:.1f})")
        out.append(
            f"| {r['primitives']} | {r['motor_classes']} ({r['f5_nodes']}) "
            f"| {r['visual_classes']} "
            f"| {r['self_view_pct'][0]:.1f} / {r['self_view_pct'][1]:.1f} "
            f"| {r['trained_pct']:.1f} ({r['trained_wrong_pct']:.1f}) "
            f"| {never} | {r['sim_s']:.0f} | {r['wall_s']:.0f} "
            f"| {r['wall_s'] / r['sim_s']:.2f} |")
    first, last = rows[0], rows[-1]
    if last["primitives"] > first["primitives"]:
        per = (last["wall_s"] - first["wall_s"]) / (
            last["primitives"] - first["primitives"])
        out.append(f"\nWall time per added primitive: {per:.1f} s "
                   f"({first['primitives']} to {last['primitives']}).")
    return "\n".join(out) + "\n"


def figure(rows: list, path: pathlib.Path) -> None:
    """Recall (left) and wall seconds per simulated second (right) against
    the primitives babbled."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    n = [r["primitives"] for r in rows]
    fig, (a, b) = plt.subplots(1, 2, figsize=(9, 3.4))
    a.plot(n, [r["trained_pct"] for r in rows], "o-", label="trained views")
    if all(r["never_trained_pct"] is not None for r in rows):
        a.plot(n, [r["never_trained_pct"] for r in rows], "s-",
               label="views never trained")
    a.set(xlabel="primitives babbled", ylabel="recalled right (%)",
          ylim=(0, 102), xticks=n)
    a.legend(loc="lower left")
    b.plot(n, [r["wall_s"] / r["sim_s"] for r in rows], "o-")
    b.set(xlabel="primitives babbled", ylabel="wall s per simulated s",
          xticks=n, ylim=(0, None))
    fig.tight_layout()
    fig.savefig(path, dpi=120)


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("runs", nargs="+", type=pathlib.Path)
    parser.add_argument("--figure", type=pathlib.Path)
    args = parser.parse_args(argv)
    rows = sorted((scale_row(json.loads((run / "report.json").read_text()))
                   for run in args.runs), key=lambda r: r["primitives"])
    print(table(rows), end="")
    if args.figure:
        figure(rows, args.figure)


if __name__ == "__main__":
    main()
