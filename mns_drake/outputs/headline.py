"""A run's headline numbers: what `mns-drake compare` shows side by side
and what a sweep averages over seeds.

``headline_numbers(report)`` gives name -> (value, format) for one
report.json; names are the rows of the tables a person reads.
"""

from __future__ import annotations


def _mean(values) -> float:
    values = list(values)
    return sum(values) / len(values) if values else float("nan")


def headline_numbers(report: dict) -> dict:
    """Row name -> (value, format spec) of one run's report."""
    rows = {}
    seg = report.get("segmentation", {}).get("per_view", {})
    if seg:
        accuracy = {view: (v["start_accuracy_pct"] + v["end_accuracy_pct"])
                    / 2 for view, v in seg.items()}
        rows["segmentation F1, self view"] = (seg["v0"]["boundary_f1"], ".3f")
        rows["segmentation F1, mean of views"] = (
            _mean(v["boundary_f1"] for v in seg.values()), ".3f")
        rows["segmentation accuracy %, mean"] = (_mean(accuracy.values()),
                                                 ".1f")
        for view, v in seg.items():
            rows[f"segmentation F1, {view}"] = (v["boundary_f1"], ".3f")
            rows[f"segmentation accuracy %, {view}"] = (accuracy[view],
                                                        ".1f")
    f5 = report.get("f5")
    if f5:
        rows["F5 motor classes"] = (f5["motor_classes"], "d")
        rows["F5 true actions"] = (f5["true_actions"], "d")
        rows["F5 class purity %"] = (100 * f5["class_purity"], ".1f")
    recall = report.get("recall")
    if recall:
        for view, v in recall["per_view"].items():
            mark = "" if v["trained"] else " (untrained)"
            rows[f"recall %, {view}{mark}"] = (v["recall_rate_pct"], ".1f")
        rows["recall %, trained views"] = (recall["overall_pct"], ".1f")
        if recall.get("never_trained"):
            n = recall["never_trained"]
            rows["recall %, views never trained"] = (n["recall_pct"], ".1f")
            rows["wrong %, views never trained"] = (n["wrong_pct"], ".1f")
        if recall.get("open_set"):
            rows["never babbled, rejected %"] = (
                recall["open_set"]["rejected_pct"], ".1f")
        for row in report.get("noise", []):
            if row["salt_pepper"] > 0:
                name = "median" if row["denoise"] else "raw"
                at = f"noise {row['salt_pepper']:g}, {name}"
                rows[f"recall % at {at}"] = (row["recall_rate_pct"], ".1f")
                if "segmentation" in row:
                    rows[f"segmentation F1 at {at}"] = (
                        row["segmentation"]["boundary_f1"], ".2f")
                    rows[f"recall % at {at}, clean segments"] = (
                        row["clean_segments_recall_pct"], ".1f")
        # None: nothing imitated or recognised, no row (not its best).
        for name, value, fmt in (
                ("imitation joint RMS (rad)",
                 report["imitation"]["joint_rmse_rad"], ".4f"),
                ("early recognition (share seen)",
                 report["early_recognition_fraction"], ".2f")):
            if value is not None:
                rows[name] = (value, fmt)
    rows["wall time (s)"] = (report["timing"]["wall_s"], ".0f")
    return rows
