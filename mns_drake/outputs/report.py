"""The run's report: ``report.json`` (the contract, schema
``REPORT_SCHEMA``) and ``report.md``, the same numbers as tables."""

from __future__ import annotations

import importlib.metadata
import json
import pathlib

from pydrake.common.yaml import yaml_dump_typed

from mns_drake.perception.body_parts import PARTS
from mns_drake.perception.visibility import HIDDEN_SHARE
from mns_drake.persistence import write_atomically
from mns_drake.scenario import Scenario

REPORT_SCHEMA = 1


def report_markdown(report: dict) -> str:
    """The report's numbers as tables a person reads."""
    lines = ["# mns-drake run", "",
             f"Seed {report['seed']}, Drake {report['drake_version']}; "
             f"{report['timing']['sim_s']:.1f} s simulated in "
             f"{report['timing']['wall_s']:.1f} s.", ""]
    seg = report.get("segmentation")
    if seg:
        lines += _segmentation_lines(seg)
    if report.get("f5"):
        lines += _f5_lines(report["f5"])
    if report.get("association"):
        lines += _association_lines(report["association"])
    if report.get("recall"):
        lines += _recall_lines(report["recall"]) + _noise_lines(report)
    if report.get("behaviours"):
        lines += _behaviour_lines(report["behaviours"])
    lines += _detector_lines(report.get("body_part_detector"))
    return "\n".join(lines) + "\n"


def _segmentation_lines(seg: dict) -> list:
    """Table 1: each view's segmentation, then each action's."""
    lines = []
    lines += ["## Segmentation (Table 1)", "",
              "Per view: STSp's primitives against the joint-based "
              "truth; F1 within +/-3 frames.", "",
              "| view | start acc % | end acc % | F1 | mean abs error "
              "(frames) | raw-difference F1 | hidden actions | "
              "start / end acc % of the others |",
              "|---|---|---|---|---|---|---|---|"]
    for view, v in seg["per_view"].items():
        b = seg["baseline_raw_difference"]["per_view"][view]
        hidden = seg.get("hidden_actions", {}).get(view, [])
        lines.append(f"| {view} | {v['start_accuracy_pct']:.1f} | "
                     f"{v['end_accuracy_pct']:.1f} | "
                     f"{v['boundary_f1']:.3f} | "
                     f"{v['mean_abs_error_frames']:.2f} | "
                     f"{b['boundary_f1']:.3f} | "
                     f"{', '.join(hidden) or '-'} | "
                     f"{v['visible_start_accuracy_pct']:.1f} / "
                     f"{v['visible_end_accuracy_pct']:.1f} |")
    share = f"{100 * HIDDEN_SHARE:g} %"
    lines += ["", f"Hidden action: the view sees under {share} of its "
              "median action's image change along the action. Hidden "
              f"boundary (+): at that pose the view shows under {share} "
              "of the most it shows of the moving limb along the path "
              "(label images). The others' accuracies leave out both. "
              "Robot posed along each path and rendered: "
              "`mns_drake/perception/visibility.py`."]
    views = list(seg["per_view_action"])
    lines += ["", "Per action and view: start / end accuracy (%); "
              "* action hidden from that view, + boundary hidden.", "",
              "| action | " + " | ".join(views) + " |",
              "|---|" + "---|" * len(views)]
    for label in seg["per_action"]:
        cells = []
        for view in views:
            a = seg["per_view_action"][view].get(label)
            star = "*" if label in seg.get("hidden_actions", {}).get(
                view, []) else ""
            at = seg.get("hidden_boundaries", {}).get(view, {})
            mark = {side: "+" if label in at.get(side, []) else ""
                    for side in ("start", "end")}
            cells.append(f"{a['start_accuracy_pct']:.1f}{mark['start']}"
                         f" / {a['end_accuracy_pct']:.1f}{mark['end']}"
                         f"{star}" if a else "-")
        lines.append(f"| {label} | " + " | ".join(cells) + " |")
    return lines


def _f5_lines(f5: dict) -> list:
    """F5's motor classes and the vigilance sweep."""
    lines = []
    lines += ["", "## F5 (TGAR-HMM)", "",
              f"{f5['motor_classes']} motor classes for "
              f"{f5['true_actions']} true actions from "
              f"{f5['segments_learned']} segments; purity "
              f"{100 * f5['class_purity']:.1f} %; {f5['nodes']} nodes; "
              f"compression ratio {f5['compression_ratio']:.2f}; "
              f"generalisation error {f5['generalization_error']:.4f} "
              f"rad; {_regeneration(f5['regeneration_rms_rad'])}", "",
              "| vigilance | nodes | classes | CR | error (rad) |",
              "|---|---|---|---|---|"]
    for row in f5["vigilance_sweep"]:
        lines.append(f"| {row['vigilance']} | {row['nodes']} | "
                     f"{row['motor_classes']} | "
                     f"{row['compression_ratio']:.2f} | "
                     f"{row['generalization_error']:.4f} |")
    return lines


def _association_lines(association: dict) -> list:
    """What PF and STSa memorised."""
    lines = []
    lines += ["", "## Association (PF, STSa)", "",
              f"{association['primitives']} primitives babbled with "
              "STSp and F5 frozen; PF memorized "
              f"{association['pf']['pairs_learned']} self-view "
              f"sequences ({association['pf']['visual_classes']} visual "
              "classes)" + (
                  f", STSa {association['stsa']['pairs_learned']} over "
                  f"{len(association['stsa']['per_stream'])} views "
                  f"({association['stsa']['visual_classes']} visual "
                  f"classes, {association['stsa']['units']} units)"
                  if "stsa" in association else "") + ". Episodes of one "
              "primitive joined into one sequence: PF "
              f"{association['pf'].get('episodes_joined', 0)}" + (
                  f", STSa {association['stsa'].get('episodes_joined', 0)}"
                  if "stsa" in association else "") + "."]
    return lines


def _recall_lines(recall: dict) -> list:
    """Table 2, per view, and its summary."""
    lines = []
    lines += ["", "## Recall (Table 2)", "",
              "Per view: the partner's primitives whose recalled motor "
              "class is the true action (self view: PF; others: STSa -> "
              "AIP); the trained channel it is read through and how it "
              "was chosen (pixels: its part detectors' vote shares; "
              "declared: its pose), beside the one nearest by declared "
              "pose (a diagnostic).", "",
              "| view | trained | read through | by | nearest by pose | "
              "trials | correct | wrong | failed | "
              "recall % | recalls of joined episodes | never babbled: "
              "rejected |",
              "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for view, v in recall["per_view"].items():
        wrong = v["trials"] - v["correct"] - v["failed"]
        unknown = (f"{v['unknown_rejected']} / {v['unknown_trials']}"
                   if v.get("unknown_trials") else "-")
        lines.append(f"| {view} | {'yes' if v['trained'] else 'no'} | "
                     f"{v.get('seen_through', view)} | "
                     f"{v.get('routed_by', '-')} | "
                     f"{v.get('nearest_by_geometry', '-')} | "
                     f"{v['trials']} | {v['correct']} | {wrong} | "
                     f"{v['failed']} | {v['recall_rate_pct']:.1f} | "
                     f"{v.get('joined_recalls', 0)} | {unknown} |")
    lines += ["", f"Overall (trained views): {recall['overall_pct']:.1f}"
              " %."]
    if recall.get("not_recalled"):
        lines += ["Not recalled (STSa disabled: only the self view is): "
                  + ", ".join(recall["not_recalled"]) + "."]
    if recall.get("never_trained"):
        n = recall["never_trained"]
        lines += [f"Views never trained ({n['views']}): "
                  f"{n['recall_pct']:.1f} % right, {n['wrong_pct']:.1f} "
                  "% wrong (the rest failed explicitly)."]
    if recall.get("open_set"):
        lines += ["Primitives never babbled, rejected (failed "
                  f"explicitly): {recall['open_set']['rejected_pct']:.1f}"
                  " % over every view."]
    return lines


def _pct(value) -> str:
    return "-" if value is None else f"{value:.1f}"


def _behaviour_lines(behaviours: dict) -> list:
    """The behaviours table, per view, and its summary."""
    lines = ["", "## Behaviours", "",
             "Each view learns from its own recalls of each behaviour "
             "watched, named by the teacher (learned by some view: "
             f"{', '.join(behaviours['learned']) or 'none'}). "
             "Per view: the behaviours performed after, named right, "
             "wrong or none; the chains that are no behaviour, rejected.",
             "", "| view | trained | learned | behaviours | right | wrong | "
             "failed | right % | unknown chains rejected |",
             "|---|---|---|---|---|---|---|---|---|"]
    for view, v in behaviours["per_view"].items():
        lines.append(f"| {view} | {'yes' if v['trained'] else 'no'} | "
                     f"{len(v['learned'])} | "
                     f"{v['trials']} | {v['correct']} | {v['wrong']} | "
                     f"{v['failed']} | {_pct(v['recognised_pct'])} | "
                     f"{v['unknown_rejected']} / {v['unknown_trials']} |")
    for part, title in (("trained", "Trained views"),
                        ("never_trained", "Views never trained")):
        t = behaviours[part]
        if t:
            lines.append(f"{title} ({t['views']}): "
                         f"{_pct(t['recognised_pct'])} % right, "
                         f"{_pct(t['wrong_pct'])} % wrong; unknown chains "
                         f"{_pct(t['unknown_rejected_pct'])} % rejected.")
    m = behaviours["imitation"]
    if m["joint_rmse_rad"] is not None:
        lines.append(f"Imitation of whole behaviours (self view; F5 plays "
                     f"each behaviour named as one movement): "
                     f"{len(m['behaviours'])} imitated; joint RMS after DTW "
                     f"mean {m['joint_rmse_rad']:.4f} rad, max "
                     f"{m['max_rmse_rad']:.4f} rad.")
    return lines


def _noise_lines(report: dict) -> list:
    """Fig 15's noise curve, early recognition and imitation."""
    lines = []
    lines += ["", "Noise (self view, Fig 15): each noisy stream cut by "
              "its own STSp; beside it, cut by the clean view's "
              "segments (a diagnostic).", "",
              "| salt and pepper | denoised | recall % | segmentation "
              "F1 | recall %, clean segments |", "|---|---|---|---|---|"]
    for row in report["noise"]:
        lines.append(f"| {row['salt_pepper']} | "
                     f"{'yes' if row['denoise'] else 'no'} | "
                     f"{row['recall_rate_pct']:.1f} | "
                     f"{row['segmentation']['boundary_f1']:.2f} | "
                     f"{row['clean_segments_recall_pct']:.1f} |")
    return lines + ["", _early_recognition(
        report["early_recognition_fraction"]), "",
        _imitation(report["imitation"])]


def _regeneration(rms: dict) -> str:
    if rms["mean"] is None:
        return "no segment regenerated."
    return (f"regeneration RMS (after DTW) median {rms['median']:.4f}, "
            f"mean {rms['mean']:.4f}, max {rms['max']:.4f} rad; "
            f"{100 * rms['share_below_0_05']:.1f} % of segments below "
            "0.05 rad.")


def _early_recognition(fraction: float | None) -> str:
    if fraction is None:
        return "Early recognition: no primitive recognised."
    return (f"Early recognition: on average {100 * fraction:.0f} % of a "
            "primitive is seen before its class is right and stays right.")


def _imitation(imitation: dict) -> str:
    if imitation["joint_rmse_rad"] is None:
        return "Imitation: no primitive played."
    return (f"Imitation: {len(imitation['primitives'])} primitives played; "
            f"joint RMS after DTW mean {imitation['joint_rmse_rad']:.4f} "
            f"rad, max {imitation['max_rmse_rad']:.4f} rad.")


def _detector_lines(detector: dict | None) -> list:
    """The part detectors' accuracy on the partner and the routing they
    would give (``outputs/scoring/body_parts.py``) as a table."""
    if not detector:
        return []
    lines = ["", "## Body parts from depth (the part detectors)", "",
             "Per view: the partner posed at its logged joint angles, the "
             "detector of the channel it is seen through against the label "
             "image (offline, outside the model's path): frames with torso "
             "and head found, median centroid error per part (pixels).", "",
             "| view | seen through | frames | "
             "found % | " + " | ".join(PARTS) + " | mean |",
             "|---|---|---|---|" + "---|" * (len(PARTS) + 1)]
    for view, v in detector["per_view"].items():
        errors = v["centroid_error_px"]
        lines.append(f"| {view} | {v['seen_through']} | {v['frames']} | "
                     f"{v['found_pct']:.0f} | "
                     + " | ".join(f"{errors[p]:.1f}" if p in errors else "-"
                                  for p in PARTS)
                     + f" | {v['mean_centroid_error_px']:.1f} |")
    return lines


def write_report(out_dir, scenario: Scenario, body: dict) -> dict:
    """The report (the contract's head, then ``body``) into report.json
    and report.md; returns it."""
    report = {
        "schema": REPORT_SCHEMA,
        "scenario": yaml_dump_typed(scenario),
        "seed": scenario.random_seed,
        "drake_version": importlib.metadata.version("drake"),
        **body}
    out_dir = pathlib.Path(out_dir)
    write_atomically(out_dir / "report.md", report_markdown(report).encode())
    write_atomically(out_dir / "report.json",
                     json.dumps(report, indent=1).encode())
    return report
