"""``mns-drake compare RUN_DIR ...``: the headline numbers of runs side by
side (a Markdown table), e.g. the full model against its ablations."""

from __future__ import annotations

import json
import pathlib


def _headline(report: dict) -> dict:
    """Row name -> value (a string) of one run's report."""
    rows = {}
    seg = report.get("segmentation", {}).get("per_view", {})
    if seg:
        f1 = [v["boundary_f1"] for v in seg.values()]
        rows["segmentation F1, self view"] = f"{seg['v0']['boundary_f1']:.3f}"
        rows["segmentation F1, mean of views"] = f"{sum(f1) / len(f1):.3f}"
        acc = [(v["start_accuracy_pct"] + v["end_accuracy_pct"]) / 2
               for v in seg.values()]
        rows["segmentation accuracy %, mean"] = f"{sum(acc) / len(acc):.1f}"
    f5 = report.get("f5")
    if f5:
        rows["F5 motor classes / actions"] = \
            f"{f5['motor_classes']} / {f5['true_actions']}"
    recall = report.get("recall")
    if recall:
        for view, v in recall["per_view"].items():
            mark = "" if v["trained"] else " (untrained)"
            rows[f"recall %, {view}{mark}"] = f"{v['recall_rate_pct']:.1f}"
        rows["recall %, trained views"] = f"{recall['overall_pct']:.1f}"
        if recall.get("never_trained"):
            n = recall["never_trained"]
            rows["recall %, views never trained (wrong %)"] = \
                f"{n['recall_pct']:.1f} ({n['wrong_pct']:.1f})"
        if recall.get("open_set"):
            rows["never babbled, rejected %"] = \
                f"{recall['open_set']['rejected_pct']:.1f}"
        for row in report.get("noise", []):
            if row["salt_pepper"] == 0.2:
                name = "median" if row["denoise"] else "raw"
                rows[f"recall % at noise 0.2, {name}"] = \
                    f"{row['recall_rate_pct']:.1f}"
        rows["imitation joint RMS (rad)"] = \
            f"{report['imitation']['joint_rmse_rad']:.4f}"
        rows["early recognition (share seen)"] = \
            f"{report['early_recognition_fraction']:.2f}"
    rows["wall time (s)"] = f"{report['timing']['wall_s']:.0f}"
    return rows


def compare_runs(run_dirs) -> str:
    """The Markdown table of the runs' headline numbers (a column a run).
    Raises FileNotFoundError / ValueError naming a run without a readable
    report.json."""
    columns = {}
    for run in run_dirs:
        path = pathlib.Path(run) / "report.json"
        if not path.is_file():
            raise FileNotFoundError(f"'{path}' does not exist (not a run "
                                    "folder)")
        try:
            columns[str(run)] = _headline(json.loads(path.read_text()))
        except (json.JSONDecodeError, KeyError, TypeError) as e:
            raise ValueError(f"'{path}' is not a readable report "
                             f"({type(e).__name__}: {e})") from None
    names = []
    for rows in columns.values():
        names += [n for n in rows if n not in names]
    lines = ["| | " + " | ".join(columns) + " |",
             "|---|" + "---|" * len(columns)]
    for name in names:
        lines.append(f"| {name} | " + " | ".join(
            rows.get(name, "-") for rows in columns.values()) + " |")
    return "\n".join(lines) + "\n"
