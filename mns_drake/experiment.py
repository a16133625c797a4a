"""The experiment: babbling before the mirror, association, recall; the report.

``run(scenario=..., out_dir=...)`` draws each phase's schedule from the
scenario's seed and simulates its diagram: the observer babbles before its
mirror twin while every camera renders (STSp and F5 learn), babbles again
with both frozen (PF, STSa and AIP learn), then watches a partner from
every perspective and imitates it. Each phase is scored against the
ground-truth primitives recovered from the sensed joint angles, and the
run's files are written (``report.json``, ``report.md``, figures,
recordings, diagrams, ``model.npz``). ``recall_only`` is the recall phase
on a saved model.
"""

from __future__ import annotations

import dataclasses
import importlib.metadata
from collections import Counter
import json
import pathlib
import shutil
import subprocess
import time

import cv2
import numpy as np
import tqdm
from pydrake.common.yaml import yaml_dump_typed
from pydrake.geometry import Meshcat, MeshcatParams
from pydrake.systems.analysis import Simulator
from threadpoolctl import threadpool_limits

from mns_drake.build import (
    BuildMnsDiagram, Learned, MnsDiagram, feature_views)
from mns_drake.areas.f5 import make_repertoire
from mns_drake.figures import (
    early_figure, noise_figure, significance_figure, trajectory_figure,
    vigilance_figure)
from mns_drake.metrics import aligned_rms, segmentation_scores
from mns_drake.visibility import HIDDEN_SHARE, Visibility, measure_visibility
from mns_drake.persistence import (
    ModelFileError, load_model, save_model, write_atomically)
from mns_drake.robot.actions import Schedule, joint_segments, make_schedule
from mns_drake.robot.darwin_op import (
    ARM_INDICES, ARM_JOINTS, mirror_matrix, rest_pose)
from mns_drake.scenario import Scenario
from mns_drake.signals import save_signals

REPORT_SCHEMA = 1


_SCHEDULE_STREAMS = {"babbling": 0, "association": 1, "recall": 2}


def phase_schedule(scenario: Scenario, phase: str) -> Schedule:
    """The schedule of a phase of ``scenario``, drawn from its seed (each
    phase from its own random stream)."""
    b = {"babbling": scenario.babbling, "association": scenario.association,
         "recall": scenario.recall.schedule}[phase]
    rng = np.random.default_rng([scenario.random_seed,
                                 _SCHEDULE_STREAMS[phase]])
    return make_schedule(labels=scenario.actions_of(b),
                         repetitions=b.repetitions,
                         duration_range_s=b.duration_range_s,
                         pause_range_s=b.pause_range_s,
                         fluid_probability=b.fluid_probability, rng=rng,
                         head_tilt=scenario.robot.head_tilt_rad)


def make_meshcat(host: str = "localhost", port: int | None = None) -> Meshcat:
    """A Meshcat server bound to ``host`` only (never all interfaces unless
    asked)."""
    return Meshcat(MeshcatParams(host=host, port=port))


def make_simulator(mns: MnsDiagram) -> Simulator:
    """A simulator of ``mns`` with both robots posed where its schedule
    starts (not yet initialised)."""
    simulator = Simulator(mns.diagram)
    context = simulator.get_mutable_context()
    schedule, scene = mns.schedule, mns.scene
    q0, _ = schedule.desired_state(0.0)
    actor, other = (("partner", "observer") if mns.phase == "recall"
                    else ("observer", "twin"))
    scene.SetPositions(context, actor, q0 if actor == "observer"
                       else mirror_matrix() @ q0)
    scene.SetPositions(context, other, mirror_matrix() @ q0
                       if other == "twin" else rest_pose(schedule.head_tilt))
    return simulator


_ONE_BLAS_THREAD = {"limits": 1, "user_api": "blas"}


def single_threaded_blas():
    """A context in which BLAS runs on one thread, as a simulation should:
    the areas' linear algebra is on matrices of at most a few hundred rows,
    too small to split, and a second BLAS thread only contends with the
    renderer's. Over 10 s of the default babbling with another process
    on the second core, the eigen-decompositions of Inc-KSFA took 5.9 s
    on two threads and 0.14 s on one."""
    return threadpool_limits(**_ONE_BLAS_THREAD)


@threadpool_limits.wrap(**_ONE_BLAS_THREAD)
def simulate(mns: MnsDiagram, *, snapshot_times=(), record: bool = True,
             realtime_rate: float = 0.0, progress: bool = False):
    """Simulates ``mns`` over its schedule (BLAS on one thread: see
    ``single_threaded_blas``).

    Returns the root context and, per snapshot time, every camera's image
    (view -> H x W x 3 uint8 RGB). With ``progress``, a progress bar on
    stderr shows the phase, simulated time and the time left.
    """
    simulator = make_simulator(mns)
    simulator.set_target_realtime_rate(realtime_rate)
    context = simulator.get_mutable_context()
    schedule, scene = mns.schedule, mns.scene
    if record and mns.visualizer is not None:
        # Live (real time) runs also update the browser while recording.
        mns.visualizer.StartRecording(
            set_transforms_while_recording=realtime_rate > 0)
    simulator.Initialize()
    bar = tqdm.tqdm(total=round(schedule.end_time, 2), unit="sim s",
                    desc=mns.phase, disable=not progress, leave=False,
                    bar_format="{desc}: {n:.1f}/{total:.1f} sim s "
                               "|{bar}| {elapsed}<{remaining}")

    def advance(t):
        # In steps of a simulated second, so the bar moves.
        while context.get_time() < t:
            before = context.get_time()
            simulator.AdvanceTo(min(t, before + 1.0))
            bar.update(context.get_time() - before)

    snapshots = []
    for t in sorted(snapshot_times):
        advance(t)
        images = {}
        for view, port in scene.cameras.items():
            image = port.Eval(port.get_system().GetMyContextFromRoot(context))
            images[view] = np.array(image.data[..., :3])
        snapshots.append((t, images))
    advance(schedule.end_time)
    bar.close()
    if record and mns.visualizer is not None:
        mns.visualizer.StopRecording()
        mns.visualizer.PublishRecording()
    return context, snapshots


def contact_sheet(images: dict) -> np.ndarray:
    """The views side by side, each labelled with its name (RGB)."""
    tiles = []
    for view, image in images.items():
        tile = np.ascontiguousarray(image).copy()
        cv2.putText(tile, view, (3, 12), cv2.FONT_HERSHEY_SIMPLEX, 0.4,
                    (255, 255, 255), 1, cv2.LINE_AA)
        tiles.append(tile)
    return np.hstack(tiles)


def _mean(values):
    return float(np.mean(values)) if len(values) else 0.0


def score_segmentation(mns: MnsDiagram, context, truth,
                       visibility: Visibility | None = None) -> dict:
    """Table 1: each view's found primitives against the joint-based truth,
    per view and per action, for STSp and for the raw-difference baseline.
    ``visibility``: what each camera can see (``visibility``); each view's
    accuracies are also given over what it sees (``visible_*``): a start
    (end) counts unless the action is hidden from the view or the moving
    limb is hidden at that boundary."""
    hidden = visibility.hidden_actions() if visibility else {}
    boundaries = visibility.hidden_boundaries() if visibility else {}
    true_frames = [(g.start, g.end) for g in truth]
    labels = [g.label for g in truth]
    result = {"per_view": {}, "per_action": {}, "per_view_action": {},
              "hidden_actions": {view: sorted(set(hidden.get(view, ()))
                                              & set(labels))
                                 for view in mns.stsp},
              "hidden_boundaries": {
                  view: {side: sorted(set(labels_) & set(labels))
                         for side, labels_ in boundaries[view].items()}
                  for view in mns.stsp if view in boundaries},
              "baseline_raw_difference": {"per_view": {}}}
    per_action = {}
    for view, area in mns.stsp.items():
        channel = area.channel(area.GetMyContextFromRoot(context))
        for found, table in ((channel.segmenter_.segments_, result),
                             (channel.baseline_.segments_,
                              result["baseline_raw_difference"])):
            scores = segmentation_scores(true_frames, found)
            table["per_view"][view] = {
                "start_accuracy_pct": _mean(scores["start_accuracy_pct"]),
                "end_accuracy_pct": _mean(scores["end_accuracy_pct"]),
                "boundary_f1": scores["boundary_f1"],
                "precision": scores["precision"],
                "recall": scores["recall"],
                "mean_abs_error_frames": scores["mean_abs_error_frames"],
                "found": len(found), "true": len(true_frames)}
            hidden_at = result["hidden_boundaries"].get(view, {})
            for side in ("start", "end"):
                key = f"{side}_accuracy_pct"
                unseen = set(result["hidden_actions"][view]) | set(
                    hidden_at.get(side, ()))
                table["per_view"][view][f"visible_{key}"] = _mean(
                    [a for a, label in zip(scores[key], labels)
                     if label not in unseen])
            if table is result:
                by_label = {}
                for label, s_acc, e_acc in zip(
                        labels, scores["start_accuracy_pct"],
                        scores["end_accuracy_pct"]):
                    by_label.setdefault(label, ([], []))
                    by_label[label][0].append(s_acc)
                    by_label[label][1].append(e_acc)
                    per_action.setdefault(label, ([], []))
                    per_action[label][0].append(s_acc)
                    per_action[label][1].append(e_acc)
                result["per_view_action"][view] = {
                    label: {"start_accuracy_pct": _mean(s),
                            "end_accuracy_pct": _mean(e)}
                    for label, (s, e) in by_label.items()}
    result["per_action"] = {
        label: {"start_accuracy_pct": _mean(s), "end_accuracy_pct": _mean(e)}
        for label, (s, e) in per_action.items()}
    return result


def _label_of(first, last, truth) -> str | None:
    """The true action overlapping frames [first, last] most, if any."""
    best, label = 0, None
    for g in truth:
        overlap = min(last, g.end) - max(first, g.start) + 1
        if overlap > best:
            best, label = overlap, g.label
    return label


def score_f5(mns: MnsDiagram, context, truth, q_sensed, scenario) -> dict:
    """F5's motor classes against the true actions, regeneration error,
    and the compression/error sweep over vigilance (Figs 13-14)."""
    state = mns.f5.state(mns.f5.GetMyContextFromRoot(context))
    repertoire = state.repertoire
    segments = [(first, last, c, _label_of(first, last, truth))
                for first, last, c in state.learned]
    names = {}
    for c in range(len(repertoire.classes_)):
        labels = [lab for _, _, k, lab in segments if k == c and lab]
        names[c] = max(set(labels), key=labels.count) if labels else None
    labelled = [(c, lab) for _, _, c, lab in segments if lab]
    purity = (sum(names[c] == lab for c, lab in labelled) / len(labelled)
              if labelled else 0.0)
    arm = q_sensed[:, ARM_INDICES]
    rms = []
    for first, last, c, _ in segments:
        O = arm[first:last + 1]
        rms.append(aligned_rms(repertoire.classes_[c].generate(len(O)), O))
    sweep = []
    for rho in scenario.f5.sweep_vigilance:
        config = dataclasses.replace(scenario.f5, vigilance=rho)
        model = make_repertoire(config)
        for first, last, _, _ in segments:
            model.learn_segment(arm[first:last + 1])
        sweep.append({"vigilance": rho, "nodes": model.n_nodes_,
                      "motor_classes": len(model.classes_),
                      "compression_ratio": model.compression_ratio(),
                      "generalization_error": model.generalization_error()})
    true_actions = {g.label for g in truth}
    return {
        "nodes": repertoire.n_nodes_, "states": repertoire.n_nodes_,
        "motor_classes": len(repertoire.classes_),
        "true_actions": len(true_actions),
        "segments_learned": len(segments),
        "class_purity": purity,
        "class_names": {str(c): n for c, n in names.items()},
        "compression_ratio": repertoire.compression_ratio(),
        "generalization_error": repertoire.generalization_error(),
        "regeneration_rms_rad": {
            "mean": _mean(rms),
            "median": float(np.median(rms)) if rms else 0.0,
            "max": float(max(rms)) if rms else 0.0,
            "share_below_0_05": _mean([r < 0.05 for r in rms])},
        "vigilance_sweep": sweep,
    }


def report_markdown(report: dict) -> str:
    """The report's numbers as tables a person reads."""
    lines = ["# mns-drake run", "",
             f"Seed {report['seed']}, Drake {report['drake_version']}; "
             f"{report['timing']['sim_s']:.1f} s simulated in "
             f"{report['timing']['wall_s']:.1f} s.", ""]
    seg = report.get("segmentation")
    if seg:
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
                  "`mns_drake/visibility.py`."]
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
    f5 = report.get("f5")
    if f5:
        lines += ["", "## F5 (TGAR-HMM)", "",
                  f"{f5['motor_classes']} motor classes for "
                  f"{f5['true_actions']} true actions from "
                  f"{f5['segments_learned']} segments; purity "
                  f"{100 * f5['class_purity']:.1f} %; {f5['nodes']} nodes; "
                  f"compression ratio {f5['compression_ratio']:.2f}; "
                  f"generalisation error {f5['generalization_error']:.4f} "
                  f"rad; regeneration RMS (after DTW) median "
                  f"{f5['regeneration_rms_rad']['median']:.4f}, mean "
                  f"{f5['regeneration_rms_rad']['mean']:.4f}, max "
                  f"{f5['regeneration_rms_rad']['max']:.4f} rad; "
                  f"{100 * f5['regeneration_rms_rad']['share_below_0_05']:.1f}"
                  " % of segments below 0.05 rad.", "",
                  "| vigilance | nodes | classes | CR | error (rad) |",
                  "|---|---|---|---|---|"]
        for row in f5["vigilance_sweep"]:
            lines.append(f"| {row['vigilance']} | {row['nodes']} | "
                         f"{row['motor_classes']} | "
                         f"{row['compression_ratio']:.2f} | "
                         f"{row['generalization_error']:.4f} |")
    association = report.get("association")
    if association:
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
    recall = report.get("recall")
    if recall:
        lines += ["", "## Recall (Table 2)", "",
                  "Per view: the partner's primitives whose recalled motor "
                  "class is the true action (self view: PF; others: STSa -> "
                  "AIP).", "",
                  "| view | trained | trials | correct | wrong | failed | "
                  "recall % | recalls of joined episodes | never babbled: "
                  "rejected |",
                  "|---|---|---|---|---|---|---|---|---|"]
        for view, v in recall["per_view"].items():
            wrong = v["trials"] - v["correct"] - v["failed"]
            unknown = (f"{v['unknown_rejected']} / {v['unknown_trials']}"
                       if v.get("unknown_trials") else "-")
            lines.append(f"| {view} | {'yes' if v['trained'] else 'no'} | "
                         f"{v['trials']} | {v['correct']} | {wrong} | "
                         f"{v['failed']} | {v['recall_rate_pct']:.1f} | "
                         f"{v.get('joined_recalls', 0)} | {unknown} |")
        lines += ["", f"Overall (trained views): {recall['overall_pct']:.1f}"
                  " %."]
        if recall.get("never_trained"):
            n = recall["never_trained"]
            lines += [f"Views never trained ({n['views']}): "
                      f"{n['recall_pct']:.1f} % right, {n['wrong_pct']:.1f} "
                      "% wrong (the rest failed explicitly)."]
        if recall.get("open_set"):
            lines += ["Primitives never babbled, rejected (failed "
                      f"explicitly): {recall['open_set']['rejected_pct']:.1f}"
                      " % over every view."]
        lines += ["", "Noise (self view, Fig 15):", "",
                  "| salt and pepper | median filter | recall % |",
                  "|---|---|---|"]
        for row in report["noise"]:
            lines.append(f"| {row['salt_pepper']} | "
                         f"{'yes' if row['denoise'] else 'no'} | "
                         f"{row['recall_rate_pct']:.1f} |")
        imitation = report["imitation"]
        lines += ["", f"Early recognition: on average "
                  f"{100 * report['early_recognition_fraction']:.0f} % of a "
                  "primitive is seen before its class is right and stays "
                  "right.", "",
                  f"Imitation: {len(imitation['primitives'])} primitives "
                  "played; joint RMS after DTW mean "
                  f"{imitation['joint_rmse_rad']:.4f} rad, max "
                  f"{imitation['max_rmse_rad']:.4f} rad."]
    return "\n".join(lines) + "\n"


def _true_primitives(mns: MnsDiagram, context, scenario, actor):
    """(times, q in the observer's convention, joint-based truth) of the
    robot that performed the phase's schedule."""
    times, q = mns.log(context, f"{actor}.q_sensed")
    if actor == "partner":
        # The partner moves the mirror of its command (an involution).
        q = q @ mirror_matrix().T
    g = scenario.ground_truth
    truth = joint_segments(times, q, mns.schedule,
                           speed_threshold=g.speed_threshold_rad_s,
                           min_frames=g.min_frames)
    return times, q, truth


def _best_record(records, g):
    """The recall whose frames overlap true primitive g most (None if
    none overlaps)."""
    best, chosen = 0, None
    for r in records:
        overlap = min(r.last, g.end) - max(r.first, g.start) + 1
        if overlap > best:
            best, chosen = overlap, r
    return chosen


def _recall_table(records, truth, class_of, names, *, trained: bool):
    """One stream's recall: per true primitive, the overlapping recall's
    motor class named by its true action (failed: none or FAILED).

    A primitive no motor class is named by was never babbled (the open
    set): it is counted apart, rejected when its recall failed
    explicitly, and stays out of the recall rate."""
    correct = failed = unknown = rejected = 0
    known = set(names.values())
    confusion = {}      # true label -> Counter of recalled labels
    outcomes = []
    for g in truth:
        r = _best_record(records, g)
        c = class_of(r) if r is not None else -1
        recalled = names.get(c) if c >= 0 else None
        if g.label in known:
            failed += recalled is None
            correct += recalled == g.label
        else:
            unknown += 1
            rejected += recalled is None
        confusion.setdefault(g.label, Counter())[recalled or "FAILED"] += 1
        outcomes.append((g, r, recalled))
    trials = len(truth) - unknown
    return {"trained": trained, "trials": trials, "correct": correct,
            "recall_rate_pct": 100.0 * correct / max(trials, 1),
            "failed": failed, "wrong": trials - correct - failed,
            "unknown_trials": unknown, "unknown_rejected": rejected,
            "unknown_rejected_pct": 100.0 * rejected / unknown
            if unknown else None,
            "recalls": len(records),
            "joined_recalls": sum(r.episodes > 1 for r in records),
            "confusion": {label: dict(row) for label, row in
                          confusion.items()}}, confusion, outcomes


def _merge_confusion(total: dict, confusion: dict) -> None:
    for label, row in confusion.items():
        total.setdefault(label, Counter()).update(row)


def early_recognition(memory, labels, V, true_label, class_of_label, names,
                      fractions) -> float:
    """The share of a primitive seen before its recalled class is right and
    stays right: prefixes of V (``recall_auto(partial=True)``) at each
    fraction, then the whole; 1.0 if the whole is not recalled right."""
    earliest = 1.0
    for f in sorted(fractions, reverse=True):
        n = max(2, int(np.ceil(f * len(V))))
        label, _ = memory.recall_auto(V[:n], labels=labels,
                                      partial=n < len(V))
        if label is None or names.get(class_of_label(label)) != true_label:
            break
        earliest = f
    return earliest


def score_recall(mns: MnsDiagram, context, scenario, learned, names,
                 ) -> dict:
    """Table 2, the noise curve (Fig 15), early recognition and imitation
    from a recall phase's diagram and context."""
    def mine(system):
        return system.GetMyContextFromRoot(context)

    times, q_partner, truth = _true_primitives(mns, context, scenario,
                                               "partner")
    pf_state = mns.pf.state(mine(mns.pf))
    pf_class = lambda r: r.response  # noqa: E731
    trained = set(scenario.view_names(trained_only=True)) & set(learned.stsp)
    per_view, aip_per_view, confusion = {}, {}, {}
    outcomes_v0 = []
    views = list(mns.scene.cameras)
    if mns.stsa is not None:
        stsa_state = mns.stsa.state(mine(mns.stsa))
        aip_memory = mns.aip.memory(mine(mns.aip))

        def aip_class(r):
            if r.response < 0:
                return -1
            c = aip_memory.recall_hetero(r.response)
            return -1 if c is None else int(c)

        for view in views:
            aip_per_view[view], conf, _ = _recall_table(
                stsa_state.recalls[view], truth, aip_class, names,
                trained=view in trained)
            if view != "v0":
                per_view[view] = aip_per_view[view]
                if view in trained:
                    _merge_confusion(confusion, conf)
    else:
        for view in views[1:]:
            per_view[view] = {"trained": view in trained,
                              "trials": len(truth), "correct": 0,
                              "recall_rate_pct": 0.0, "failed": len(truth),
                              "recalls": 0, "joined_recalls": 0,
                              "confusion": {}}
    per_view["v0"], conf, outcomes_v0 = _recall_table(
        pf_state.recalls["v0"], truth, pf_class, names, trained=True)
    _merge_confusion(confusion, conf)
    per_view = {v: per_view[v] for v in views}
    seen_through = feature_views(scenario)
    for v, row in per_view.items():
        row["seen_through"] = seen_through.get(v, v)

    def share(rows, key="correct"):
        return 100.0 * sum(v[key] for v in rows) / max(
            sum(v["trials"] for v in rows), 1)

    trained_rows = [v for v in per_view.values() if v["trained"]]
    untrained_rows = [v for v in per_view.values() if not v["trained"]]
    overall = share(trained_rows)
    for row in per_view.values():
        row.setdefault("wrong", row["trials"] - row["correct"]
                       - row["failed"])
    never_trained = {
        "recall_pct": share(untrained_rows),
        "wrong_pct": share(untrained_rows, "wrong"),
        "views": len(untrained_rows)} if untrained_rows else None
    unknown = [v for v in per_view.values() if v.get("unknown_trials")]
    open_set = {
        "rejected_pct": 100.0 * sum(v["unknown_rejected"] for v in unknown)
        / sum(v["unknown_trials"] for v in unknown),
        "per_view_rejected_pct": {
            view: v["unknown_rejected_pct"] for view, v in per_view.items()
            if v.get("unknown_trials")}} if unknown else None

    # Fig 15: the self view's noisy copies, delimited by its clean segments.
    noise = [{"salt_pepper": 0.0, "denoise": False,
              "recall_rate_pct": per_view["v0"]["recall_rate_pct"]}]
    for name, (density, median) in scenario.noise_streams().items():
        table, _, _ = _recall_table(pf_state.recalls[name], truth, pf_class,
                                    names, trained=True)
        noise.append({"salt_pepper": density, "denoise": bool(median),
                      "recall_rate_pct": table["recall_rate_pct"],
                      "stream": name})
    noise.sort(key=lambda row: (row["denoise"], row["salt_pepper"]))

    # Early recognition on the self view (PF).
    labels = mns.pf.labels_of(pf_state.memory, "v0")
    class_of_label = pf_state.memory.recall_hetero
    fractions = np.linspace(0.1, 1.0, 10)
    early = [early_recognition(pf_state.memory, labels, r.V, g.label,
                               class_of_label, names, fractions)
             for g, r, recalled in outcomes_v0 if recalled == g.label]

    # Imitation: each primitive the observer played after a self-view
    # recall against the partner's demonstration (arm joints, DTW).
    _, q_observer = mns.log(context, "observer.q_sensed")
    f5_state = mns.f5.state(mine(mns.f5))
    by_record = {id(r): g for g, r, _ in outcomes_v0 if r is not None}
    records = pf_state.recalls["v0"]
    imitation = []
    played = f5_state.played
    for k, (count, start, n_frames, c) in enumerate(played):
        g = by_record.get(id(records[count - 1]))
        if g is None:
            continue
        stop = min(start + n_frames, len(q_observer),
                   played[k + 1][1] if k + 1 < len(played) else np.inf)
        executed = q_observer[start:int(stop), ARM_INDICES]
        demo = q_partner[g.start:g.end + 1, ARM_INDICES]
        if len(executed) >= 2:
            imitation.append({"label": g.label,
                              "played": names.get(c),
                              "rms_rad": aligned_rms(executed, demo)})
    return {
        "recall": {"per_view": per_view, "overall_pct": overall,
                   "never_trained": never_trained, "open_set": open_set,
                   "confusion": confusion,
                   "pathways": {"pf": {"v0": per_view["v0"]},
                                "aip": aip_per_view}},
        "imitation": {
            "joint_rmse_rad": _mean([m["rms_rad"] for m in imitation]),
            "max_rmse_rad": max([m["rms_rad"] for m in imitation],
                                default=0.0),
            "primitives": imitation},
        "noise": noise,
        "early_recognition_fraction": _mean(early),
        "early_recognition": {"fractions": early},
        "true_primitives": len(truth),
    }


def _phase_signals(mns: MnsDiagram, context, truth) -> tuple:
    """(every logged signal -> (t, x), the true primitives' frames)."""
    return ({name: mns.log(context, name) for name in mns.loggers},
            [(g.start, g.end) for g in truth])


def _write_diagram(mns: MnsDiagram, out_dir, name: str) -> None:
    dot = mns.diagram.GetGraphvizString(max_depth=1)
    write_atomically(out_dir / f"{name}.dot", dot.encode())
    if shutil.which("dot"):
        svg = subprocess.run(["dot", "-Tsvg"], input=dot.encode(),
                             capture_output=True, check=True).stdout
        write_atomically(out_dir / f"{name}.svg", svg)


def run_recall(*, scenario: Scenario, learned: Learned, class_names: dict,
               out_dir, meshcat: Meshcat | None = None,
               realtime_rate: float = 0.0, progress: bool = False,
               signals: dict | None = None) -> dict:
    """The recall phase on what was learned: returns the report's recall
    parts and writes its figures, recording and diagram into ``out_dir``;
    its logged signals go into ``signals`` (phase -> ...)."""
    out_dir = pathlib.Path(out_dir)
    (out_dir / "figures").mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    if meshcat is not None:
        meshcat.Delete()
    mns = BuildMnsDiagram(scenario=scenario,
                          schedule=phase_schedule(scenario, "recall"),
                          phase="recall", learned=learned, meshcat=meshcat)
    context, _ = simulate(mns, realtime_rate=realtime_rate,
                          progress=progress)
    result = score_recall(mns, context, scenario, learned, class_names)
    if signals is not None:
        signals["recall"] = _phase_signals(
            mns, context, _true_primitives(mns, context, scenario,
                                           "partner")[2])
    result["recall_wall_s"] = time.perf_counter() - t0
    result["recall_sim_s"] = mns.schedule.end_time
    noise_figure(out_dir / "figures" / "recall_noise.png", result["noise"])
    early_figure(out_dir / "figures" / "early_recognition.png",
                 result["early_recognition"]["fractions"])
    if meshcat is not None:
        write_atomically(out_dir / "recording_recall.html",
                         meshcat.StaticHtml().encode())
    _write_diagram(mns, out_dir, "diagram_recall")
    return result


def _save(out_dir, scenario, learned: Learned, class_names, f5_segments):
    save_model(out_dir / "model.npz", scenario_yaml=yaml_dump_typed(scenario),
               learned={"stsp": learned.stsp, "f5": learned.f5,
                        "f5_segments": f5_segments,
                        "f5_class_names": {int(c): n for c, n in
                                           class_names.items()},
                        "pf": learned.pf, "stsa": learned.stsa,
                        "stsa_units": learned.stsa_units,
                        "aip": learned.aip})


def load_learned(path) -> tuple[Learned, dict, str]:
    """(learned, motor class names, scenario YAML) of a model file."""
    data, scenario_yaml = load_model(path)
    missing = {"stsp", "f5", "pf", "f5_class_names"} - {
        k for k, v in data.items() if v is not None}
    if missing:
        raise ModelFileError(f"model file '{path}' lacks "
                             f"{', '.join(sorted(missing))}: it was not "
                             "written by a full run")
    learned = Learned(stsp=data["stsp"], f5=data["f5"], pf=data["pf"],
                      stsa=data.get("stsa"),
                      stsa_units=data.get("stsa_units") or {},
                      aip=data.get("aip"))
    return learned, data["f5_class_names"], scenario_yaml


def recall_only(*, model_path, scenario: Scenario, out_dir,
                meshcat: Meshcat | None = None, realtime_rate: float = 0.0,
                progress: bool = False) -> dict:
    """``mns-drake recall``: the recall phase alone on a saved model."""
    t0 = time.perf_counter()
    learned, names, _ = load_learned(model_path)
    # A perspective the model has no STSp for is one never trained.
    scenario = dataclasses.replace(scenario, perspectives=[
        dataclasses.replace(p, trained=p.trained and p.name in learned.stsp)
        for p in scenario.perspectives])
    if learned.stsa is None:
        # Learned without STSa (an ablation): recall without it too.
        scenario = dataclasses.replace(scenario, stsa=dataclasses.replace(
            scenario.stsa, enabled=False))
    signals = {}
    result = run_recall(scenario=scenario, learned=learned,
                        class_names=names, out_dir=out_dir, meshcat=meshcat,
                        realtime_rate=realtime_rate, progress=progress,
                        signals=signals)
    save_signals(pathlib.Path(out_dir) / "signals.npz", signals,
                 scenario.camera.fps)
    return _write_report(out_dir, scenario, {
        "model": str(model_path),
        "timing": {"wall_s": time.perf_counter() - t0,
                   "sim_s": result.pop("recall_sim_s"),
                   "learning_wall_s": 0.0,
                   "recall_wall_s": result.pop("recall_wall_s")},
        **result})


def _write_report(out_dir, scenario: Scenario, body: dict) -> dict:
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


def run(*, scenario: Scenario, out_dir, meshcat: Meshcat | None = None,
        realtime_rate: float = 0.0, progress: bool = False) -> dict:
    """Runs ``scenario``: babbling, association, recall; writes into
    ``out_dir``.

    Files: ``report.json``, ``report.md``, ``model.npz`` (everything
    learned), ``segments.json`` (the ground truth), ``figures/*.png``,
    ``frames/*.png`` (every camera at the end of the first raise, and a
    contact sheet), ``recording.html`` (the Meshcat replay of babbling;
    ``recording_recall.html`` of recall) and ``diagram.dot`` (and
    ``diagram.svg`` where Graphviz is installed; ``diagram_recall.*`` for
    the recall phase). Returns the report.
    """
    out_dir = pathlib.Path(out_dir)
    (out_dir / "frames").mkdir(parents=True, exist_ok=True)
    t_start = time.perf_counter()
    schedule = phase_schedule(scenario, "babbling")
    meshcat = meshcat or make_meshcat()
    mns = BuildMnsDiagram(scenario=scenario, schedule=schedule,
                          phase="babbling", meshcat=meshcat)
    first = schedule.primitives[0]
    context, snapshots = simulate(mns, snapshot_times=[first.t1 + 0.1],
                                  realtime_rate=realtime_rate,
                                  progress=progress)
    babbling_wall_s = time.perf_counter() - t_start

    times, q_sensed, truth = _true_primitives(mns, context, scenario,
                                              "observer")
    _, desired = mns.log(context, "motor_babbling.desired_state")
    _, share = mns.log(context, "cameras.foreground_share")
    g = scenario.ground_truth
    commanded = joint_segments(times, desired[:, :q_sensed.shape[1]],
                               schedule,
                               speed_threshold=g.speed_threshold_rad_s,
                               min_frames=g.min_frames)

    segmentation = score_segmentation(mns, context, truth,
                                      measure_visibility(scenario))
    f5_report = score_f5(mns, context, truth, q_sensed, scenario)
    (out_dir / "figures").mkdir(exist_ok=True)
    true_frames = [(g.start, g.end) for g in truth]
    for view, area in mns.stsp.items():
        _, zeta = mns.log(context, f"stsp_{view}.significance_ratio")
        _, smoothed = mns.log(context,
                              f"stsp_{view}.smoothed_significance_ratio")
        significance_figure(
            out_dir / "figures" / f"significance_{view}.png", view=view,
            times=times, zeta=zeta[:, 0], smoothed=smoothed[:, 0],
            tau=scenario.stsp.tau, tau_end=scenario.stsp.tau_end,
            look_ahead=scenario.stsp.look_ahead,
            true_segments=true_frames,
            found_segments=area.channel(
                area.GetMyContextFromRoot(context)).segmenter_.segments_,
            fps=scenario.camera.fps)

    vigilance_figure(out_dir / "figures" / "f5_vigilance.png",
                     f5_report["vigilance_sweep"])
    f5_state = mns.f5.state(mns.f5.GetMyContextFromRoot(context))
    if f5_state.learned:
        first, last, c = f5_state.learned[0]
        demo = q_sensed[first:last + 1, ARM_INDICES]
        trajectory_figure(
            out_dir / "figures" / "f5_generated.png", demonstrated=demo,
            generated=f5_state.repertoire.classes_[c].generate(len(demo)),
            joint_names=ARM_JOINTS, fps=scenario.camera.fps,
            title=f"class {c} "
                  f"({f5_report['class_names'][str(c)]}): demonstrated "
                  "(solid) and generated (dashed)")

    # Frames: every camera at the end of the first raise.
    _, images = snapshots[0]
    for view, image in images.items():
        cv2.imwrite(str(out_dir / "frames" / f"{view}.png"),
                    cv2.cvtColor(image, cv2.COLOR_RGB2BGR))
    cv2.imwrite(str(out_dir / "frames" / "contact_sheet.png"),
                cv2.cvtColor(contact_sheet(images), cv2.COLOR_RGB2BGR))

    # The replay and the block diagram.
    write_atomically(out_dir / "recording.html",
                     meshcat.StaticHtml().encode())
    _write_diagram(mns, out_dir, "diagram")

    segments = {"frame_rate_hz": scenario.camera.fps,
                "speed_threshold_rad_s": g.speed_threshold_rad_s,
                "schedule": [{"label": p.label, "t0": p.t0, "t1": p.t1}
                             for p in schedule.primitives],
                "ground_truth": [{"label": s.label, "start": s.start,
                                  "end": s.end} for s in truth]}
    write_atomically(out_dir / "segments.json",
                      json.dumps(segments, indent=1).encode())

    # The association phase: STSp and F5 frozen, PF, STSa and AIP learn.
    learned = mns.learned(context)
    t_association = time.perf_counter()
    association = BuildMnsDiagram(
        scenario=scenario, schedule=phase_schedule(scenario, "association"),
        phase="association", learned=learned)
    a_context, _ = simulate(association, progress=progress)
    learned = dataclasses.replace(association.learned(a_context),
                                  stsp=learned.stsp)
    association_report = score_association(association, a_context,
                                            scenario)
    association_wall_s = time.perf_counter() - t_association
    signals = {"babbling": _phase_signals(mns, context, truth),
               "association": _phase_signals(
                   association, a_context, _true_primitives(
                       association, a_context, scenario, "observer")[2])}
    learning_wall_s = time.perf_counter() - t_start
    names = {int(c): n for c, n in f5_report["class_names"].items()
             if n is not None}
    _save(out_dir, scenario, learned, names, f5_state.learned)

    recall = run_recall(scenario=scenario, learned=learned,
                        class_names=names, out_dir=out_dir, meshcat=meshcat,
                        realtime_rate=realtime_rate, progress=progress,
                        signals=signals)
    save_signals(out_dir / "signals.npz", signals, scenario.camera.fps)

    views = scenario.view_names(trained_only=True)
    wall_s = time.perf_counter() - t_start
    return _write_report(out_dir, scenario, {
        "timing": {"wall_s": wall_s,
                   "sim_s": schedule.end_time + association.schedule.end_time
                   + recall.pop("recall_sim_s"),
                   "learning_wall_s": learning_wall_s,
                   "babbling_wall_s": babbling_wall_s,
                   "babbling_sim_s": schedule.end_time,
                   "association_wall_s": association_wall_s,
                   "recall_wall_s": recall.pop("recall_wall_s")},
        "babbling": {
            "primitives": len(schedule.primitives),
            "frames": int(len(times)),
            "camera": {"width": scenario.camera.width,
                       "height": scenario.camera.height,
                       "fps": scenario.camera.fps},
            "views": {v: {"mean_foreground_share": float(share[:, i].mean()),
                          "min_foreground_share": float(share[:, i].min())}
                      for i, v in enumerate(views)},
            "ground_truth_segments": len(truth),
            "commanded_segments": len(commanded),
        },
        "segmentation": segmentation,
        "f5": f5_report,
        "association": association_report,
        **recall,
        "rejected_inputs": {
            "camera_frames": {
                view: area.channel(area.GetMyContextFromRoot(context))
                .rejected_frames_ for view, area in mns.stsp.items()},
            "joint_frames": f5_state.rejected_frames},
    })


def score_association(mns: MnsDiagram, context, scenario) -> dict:
    """What PF and STSa memorized in the association phase."""
    def summary(area):
        state = area.state(area.GetMyContextFromRoot(context))
        per_stream = {}
        for stream, *_ in state.learned:
            per_stream[stream] = per_stream.get(stream, 0) + 1
        return {"pairs_learned": len(state.learned),
                "per_stream": per_stream, "unpaired": state.unpaired,
                "episodes_joined": state.joined,
                "visual_classes": len(state.memory.memory_)}

    result = {"primitives": len(mns.schedule.primitives),
              "pf": summary(mns.pf)}
    if mns.stsa is not None:
        result["stsa"] = summary(mns.stsa)
        result["stsa"]["units"] = len(
            mns.stsa.state(mns.stsa.GetMyContextFromRoot(context)).responses)
    return result
