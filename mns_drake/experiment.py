"""The experiment: body babbling in front of the mirror, then its report.

``run(scenario=..., out_dir=...)`` draws the babbling schedule from the
scenario's seed, simulates the observer and its mirror twin while every
camera renders, recovers the ground-truth primitives from the sensed joint
angles, and writes the run's files. The brain areas and the recall phase
join as their issues land.
"""

from __future__ import annotations

import dataclasses
import importlib.metadata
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

from mns_drake.build import BuildMnsDiagram, MnsDiagram
from mns_drake.areas.f5 import make_repertoire
from mns_drake.figures import (
    significance_figure, trajectory_figure, vigilance_figure)
from mns_drake.metrics import aligned_rms, segmentation_scores
from mns_drake.persistence import save_model, write_atomically
from mns_drake.robot.actions import Schedule, joint_segments, make_schedule
from mns_drake.robot.darwin_op import (
    ARM_INDICES, ARM_JOINTS, mirror_matrix, rest_pose)
from mns_drake.scenario import Scenario

REPORT_SCHEMA = 1


def babbling_schedule(scenario: Scenario) -> Schedule:
    """The babbling schedule of ``scenario``, drawn from its seed."""
    b = scenario.babbling
    rng = np.random.default_rng([scenario.random_seed, 0])
    return make_schedule(labels=b.actions, repetitions=b.repetitions,
                         duration_range_s=b.duration_range_s,
                         pause_range_s=b.pause_range_s,
                         fluid_probability=b.fluid_probability, rng=rng,
                         head_tilt=scenario.robot.head_tilt_rad)


def make_meshcat(host: str = "localhost", port: int | None = None) -> Meshcat:
    """A Meshcat server bound to ``host`` only (never all interfaces unless
    asked)."""
    return Meshcat(MeshcatParams(host=host, port=port))


def simulate(mns: MnsDiagram, *, snapshot_times=(), record: bool = True,
             realtime_rate: float = 0.0, progress: bool = False):
    """Simulates ``mns`` over its schedule.

    Returns the root context and, per snapshot time, every camera's image
    (view -> H x W x 3 uint8 RGB). With ``progress``, a progress bar on
    stderr shows the phase, simulated time and the time left.
    """
    simulator = Simulator(mns.diagram)
    simulator.set_target_realtime_rate(realtime_rate)
    context = simulator.get_mutable_context()
    schedule, scene = mns.schedule, mns.scene
    q0, _ = schedule.desired_state(0.0)
    actor, other = (("observer", "twin") if mns.phase == "babbling"
                    else ("partner", "observer"))
    scene.SetPositions(context, actor, q0 if actor == "observer"
                       else mirror_matrix() @ q0)
    scene.SetPositions(context, other, mirror_matrix() @ q0
                       if other == "twin" else rest_pose(schedule.head_tilt))
    if record and mns.visualizer is not None:
        mns.visualizer.StartRecording(False)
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


def score_segmentation(mns: MnsDiagram, context, truth) -> dict:
    """Table 1: each view's found primitives against the joint-based truth,
    per view and per action, for STSp and for the raw-difference baseline."""
    true_frames = [(g.start, g.end) for g in truth]
    labels = [g.label for g in truth]
    result = {"per_view": {}, "per_action": {}, "per_view_action": {},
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
                  "(frames) | raw-difference F1 |", "|---|---|---|---|---|---|"]
        for view, v in seg["per_view"].items():
            b = seg["baseline_raw_difference"]["per_view"][view]
            lines.append(f"| {view} | {v['start_accuracy_pct']:.1f} | "
                         f"{v['end_accuracy_pct']:.1f} | "
                         f"{v['boundary_f1']:.3f} | "
                         f"{v['mean_abs_error_frames']:.2f} | "
                         f"{b['boundary_f1']:.3f} |")
        views = list(seg["per_view_action"])
        lines += ["", "Per action and view: start / end accuracy (%).", "",
                  "| action | " + " | ".join(views) + " |",
                  "|---|" + "---|" * len(views)]
        for label in seg["per_action"]:
            cells = []
            for view in views:
                a = seg["per_view_action"][view].get(label)
                cells.append(f"{a['start_accuracy_pct']:.1f} / "
                             f"{a['end_accuracy_pct']:.1f}" if a else "-")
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
    return "\n".join(lines) + "\n"


def run(*, scenario: Scenario, out_dir, meshcat: Meshcat | None = None,
        realtime_rate: float = 0.0, progress: bool = False) -> dict:
    """Runs the babbling phase of ``scenario`` and writes into ``out_dir``.

    Files: ``report.json``, ``report.md``, ``model.npz`` (everything
    learned), ``segments.json`` (the ground truth), ``figures/*.png``,
    ``frames/*.png`` (every camera at the end of the first raise, and a
    contact sheet), ``recording.html`` (the Meshcat replay) and
    ``diagram.dot`` (and ``diagram.svg`` where Graphviz is installed).
    Returns the report.
    """
    out_dir = pathlib.Path(out_dir)
    (out_dir / "frames").mkdir(parents=True, exist_ok=True)
    t_start = time.perf_counter()
    schedule = babbling_schedule(scenario)
    meshcat = meshcat or make_meshcat()
    mns = BuildMnsDiagram(scenario=scenario, schedule=schedule,
                          phase="babbling", meshcat=meshcat)
    first = schedule.primitives[0]
    context, snapshots = simulate(mns, snapshot_times=[first.t1 + 0.1],
                                  realtime_rate=realtime_rate,
                                  progress=progress)
    learning_wall_s = time.perf_counter() - t_start

    times, q_sensed = mns.log(context, "observer.q_sensed")
    _, desired = mns.log(context, "motor_babbling.desired_state")
    _, share = mns.log(context, "cameras.foreground_share")
    g = scenario.ground_truth
    truth = joint_segments(times, q_sensed, schedule,
                           speed_threshold=g.speed_threshold_rad_s,
                           min_frames=g.min_frames)
    commanded = joint_segments(times, desired[:, :q_sensed.shape[1]],
                               schedule,
                               speed_threshold=g.speed_threshold_rad_s,
                               min_frames=g.min_frames)

    segmentation = score_segmentation(mns, context, truth)
    f5_report = score_f5(mns, context, truth, q_sensed, scenario)
    (out_dir / "figures").mkdir(exist_ok=True)
    true_frames = [(g.start, g.end) for g in truth]
    for view, area in mns.stsp.items():
        _, zeta = mns.log(context, f"stsp_{view}.significance_ratio")
        significance_figure(
            out_dir / "figures" / f"significance_{view}.png", view=view,
            times=times, zeta=zeta[:, 0], tau=scenario.stsp.tau,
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
    dot = mns.diagram.GetGraphvizString(max_depth=1)
    write_atomically(out_dir / "diagram.dot", dot.encode())
    if shutil.which("dot"):
        svg = subprocess.run(["dot", "-Tsvg"], input=dot.encode(),
                             capture_output=True, check=True).stdout
        write_atomically(out_dir / "diagram.svg", svg)

    segments = {"frame_rate_hz": scenario.camera.fps,
                "speed_threshold_rad_s": g.speed_threshold_rad_s,
                "schedule": [{"label": p.label, "t0": p.t0, "t1": p.t1}
                             for p in schedule.primitives],
                "ground_truth": [{"label": s.label, "start": s.start,
                                  "end": s.end} for s in truth]}
    write_atomically(out_dir / "segments.json",
                      json.dumps(segments, indent=1).encode())

    views = list(mns.scene.cameras)
    wall_s = time.perf_counter() - t_start
    report = {
        "schema": REPORT_SCHEMA,
        "scenario": yaml_dump_typed(scenario),
        "seed": scenario.random_seed,
        "drake_version": importlib.metadata.version("drake"),
        "timing": {"wall_s": wall_s, "sim_s": schedule.end_time,
                   "learning_wall_s": learning_wall_s, "recall_wall_s": 0.0},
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
        "rejected_inputs": {
            "camera_frames": {
                view: area.channel(area.GetMyContextFromRoot(context))
                .rejected_frames_ for view, area in mns.stsp.items()},
            "joint_frames": f5_state.rejected_frames},
    }
    write_atomically(out_dir / "report.md", report_markdown(report).encode())
    save_model(out_dir / "model.npz", scenario_yaml=yaml_dump_typed(scenario),
               learned={
                   "stsp": {view: area.channel(area.GetMyContextFromRoot(
                       context)) for view, area in mns.stsp.items()},
                   "f5": f5_state.repertoire,
                   "f5_segments": f5_state.learned})
    write_atomically(out_dir / "report.json",
                      json.dumps(report, indent=1).encode())
    return report
