"""The experiment: babbling before the mirror, association, recall.

``run(scenario=..., out_dir=...)`` only orchestrates: each phase's diagram
is built (``build.py``) and simulated over the schedule drawn from the
seed (``simulation.py``), scored against the joint-based truth
(``scoring/``), and the run's files are written (``report.py``, figures,
recordings, diagrams, ``model.npz``). The observer babbles before its
mirror twin while every camera renders (STSp and F5 learn), babbles again
with both frozen (PF, STSa and AIP learn), then watches a partner from
every perspective and imitates it. ``recall_only`` is the recall phase on
a saved model.
"""

from __future__ import annotations

import json
import pathlib
import time

import cv2
from pydrake.common.yaml import yaml_dump_typed
from pydrake.geometry import Meshcat

from mns_drake.diagram.build import BuildMnsDiagram
from mns_drake.diagram.drawings import sub_diagrams, write_drawing
from mns_drake.diagram.phase_types import Learned, MnsDiagram
from mns_drake.distributed import shards
from mns_drake.outputs.figures import (
    early_figure,
    noise_figure,
    png,
    significance_figure,
    trajectory_figure,
    vigilance_figure,
)
from mns_drake.outputs.report import write_report
from mns_drake.outputs.scoring.behaviours import score_behaviours
from mns_drake.outputs.scoring.body_parts import detector_accuracy
from mns_drake.outputs.scoring.motor import (
    f5_segments,
    score_f5,
    vigilance_point,
)
from mns_drake.outputs.scoring.recall import recall_data, score_recall
from mns_drake.outputs.scoring.segmentation import score_segmentation
from mns_drake.outputs.scoring.truth import truth_of
from mns_drake.outputs.signals import save_signals
from mns_drake.perception.visibility import measure_visibility
from mns_drake.persistence import (
    check_out_dir,
    model_digest,
    write_atomically,
    written_whole,
)
from mns_drake.pipeline.association import association_data
from mns_drake.pipeline.babbling import (
    BabblingData,
    babbling_data,
    snapshot_times,
)
from mns_drake.pipeline.preflight import preflight
from mns_drake.pipeline.saved_model import (
    load_learned,
    recall_scenario,
    save_learned,
)
from mns_drake.pipeline.simulation import (
    contact_sheet,
    make_meshcat,
    phase_schedule,
    simulate,
)
from mns_drake.robot.actions import joint_segments
from mns_drake.robot.darwin_op import JOINT_NAMES
from mns_drake.scenario import Scenario, load_scenario


def _write_diagram(mns: MnsDiagram, out_dir, name: str) -> None:
    # The whole (its sub-diagrams a block each), then the scene and the
    # brain drawn alone.
    write_drawing(out_dir / f"{name}.dot",
                  mns.diagram.GetGraphvizString(max_depth=1))
    for part, diagram in sub_diagrams(mns).items():
        write_drawing(out_dir / f"{name}.{part}.dot",
                      diagram.GetGraphvizString(max_depth=1))


def _visibility(scenario_yaml: str):
    """``measure_visibility`` of the scenario (as YAML: a worker's task)."""
    return measure_visibility(load_scenario(extra=[("the run's scenario",
                                                    scenario_yaml)]))


def _significance_figures(beside: shards.Beside, data: BabblingData,
                          scenario, truth, times) -> dict:
    """File name -> the PNG (``beside``, later) of each view's significance
    ratio in babbling."""
    figures, true_segments = {}, [(g.start, g.end) for g in truth]
    for view, channel in data.stsp.items():
        _, zeta = data.logs[f"stsp_{view}.significance_ratio"]
        _, smoothed = data.logs[f"stsp_{view}.smoothed_significance_ratio"]
        figures[f"significance_{view}.png"] = beside.submit(
            png, significance_figure, dict(
                view=view, times=times, zeta=zeta[:, 0],
                smoothed=smoothed[:, 0], tau=scenario.stsp.tau,
                tau_end=scenario.stsp.tau_end,
                look_ahead=scenario.stsp.look_ahead,
                true_segments=true_segments,
                found_segments=channel.segmenter_.segments_,
                fps=scenario.camera.fps))
    return figures


def _babbling_files(out_dir, mns: MnsDiagram, data: BabblingData, scenario,
                    truth, q_sensed, f5_report, significance) -> None:
    """The babbling phase's figures (``significance``: see
    ``_significance_figures``), frames, replay, diagram and truth."""
    figures = out_dir / "figures"
    for name, later in significance.items():
        write_atomically(figures / name, later.result())
    vigilance_figure(figures / "f5_vigilance.png",
                     f5_report["vigilance_sweep"])
    f5_state = data.f5
    if f5_state.learned:
        first, last, c = f5_state.learned[0]
        joints = scenario.repertoire.model().moved_joints()
        demo = q_sensed[first:last + 1, joints]
        trajectory_figure(
            figures / "f5_generated.png", demonstrated=demo,
            generated=f5_state.repertoire.classes_[c].generate(len(demo)),
            joint_names=[JOINT_NAMES[j] for j in joints],
            fps=scenario.camera.fps,
            title=f"class {c} "
                  f"({f5_report['class_names'][str(c)]}): demonstrated "
                  "(solid) and generated (dashed)")

    # Frames: every camera at the end of the first raise.
    _, images = data.snapshots[0]
    for view, image in images.items():
        cv2.imwrite(str(out_dir / "frames" / f"{view}.png"),
                    cv2.cvtColor(image, cv2.COLOR_RGB2BGR))
    cv2.imwrite(str(out_dir / "frames" / "contact_sheet.png"),
                cv2.cvtColor(contact_sheet(images), cv2.COLOR_RGB2BGR))

    if data.recording is not None:
        write_atomically(out_dir / "recording.html", data.recording.encode())
    _write_diagram(mns, out_dir, "diagram")

    g = scenario.ground_truth
    segments = {"frame_rate_hz": scenario.camera.fps,
                "speed_threshold_rad_s": g.speed_threshold_rad_s,
                "schedule": [{"label": p.label, "t0": p.t0, "t1": p.t1}
                             for p in mns.schedule.primitives],
                "ground_truth": [{"label": s.label, "start": s.start,
                                  "end": s.end} for s in truth]}
    write_atomically(out_dir / "segments.json",
                     json.dumps(segments, indent=1).encode())


def _babbling_report(data: BabblingData, schedule, scenario, times,
                     q_sensed, truth) -> dict:
    """The report's ``babbling`` part: frames, foreground shares, and the
    commanded primitives against the sensed ones."""
    _, desired = data.logs["motor_babbling.desired_state"]
    _, share = data.logs["cameras.foreground_share"]
    g = scenario.ground_truth
    commanded = joint_segments(times, desired[:, :q_sensed.shape[1]],
                               schedule,
                               speed_threshold=g.speed_threshold_rad_s,
                               min_frames=g.min_frames)
    c = scenario.camera
    return {
        "primitives": len(schedule.primitives),
        "frames": int(len(times)),
        "camera": {"width": c.width, "height": c.height, "fps": c.fps},
        "views": {v: {"mean_foreground_share": float(share[:, i].mean()),
                      "min_foreground_share": float(share[:, i].min())}
                  for i, v in enumerate(
                      scenario.view_names(trained_only=True))},
        "ground_truth_segments": len(truth),
        "commanded_segments": len(commanded),
    }


def run_recall(*, scenario: Scenario, learned: Learned, class_names: dict,
               out_dir, meshcat: Meshcat | None = None,
               realtime_rate: float = 0.0, progress: bool = False,
               signals: dict | None = None, model_path=None,
               client=None, plugins=()) -> dict:
    """The recall phase on what was learned: returns the report's recall
    parts and writes its figures, recording and diagram into ``out_dir``;
    its logged signals go into ``signals`` (phase -> ...).

    With a Dask ``client`` (``shards.engine``) and the model saved at
    ``model_path``, the phase is simulated in shards, one a worker
    (``distributed/shards.py``: the same report but for its timing); in
    real time (watched live in Meshcat) it is one process."""
    out_dir = pathlib.Path(out_dir)
    (out_dir / "figures").mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    schedule = phase_schedule(scenario, "recall")
    recall_shards = shards.recall_shards(scenario, shards.n_shards(client)) \
        if client is not None and model_path is not None \
        and realtime_rate == 0 else []
    # One shard is the one process's diagram: no cluster for it.
    sharded = len(recall_shards) > 1
    if sharded:
        parts = shards.run_shards(
            client, "recall", scenario_yaml=yaml_dump_typed(scenario),
            shards=recall_shards, model_path=model_path, plugins=plugins,
            progress=progress)
        # The whole diagram, built not simulated: its cameras' order and
        # its drawing.
        mns = BuildMnsDiagram(scenario=scenario, schedule=schedule,
                              phase="recall", learned=learned)
        data = shards.merge_recall([p["data"] for p in parts],
                                   list(mns.scene.cameras))
        logged = shards.merge_signals(
            [p["signals"] for p in parts], list(mns.loggers),
            [p["share_columns"] for p in parts], list(mns.share_columns))
        recording = parts[0]["recording"]
    else:
        if meshcat is not None:
            meshcat.Delete()
        mns = BuildMnsDiagram(scenario=scenario, schedule=schedule,
                              phase="recall", learned=learned,
                              meshcat=meshcat)
        context, _ = simulate(mns, realtime_rate=realtime_rate,
                              progress=progress)
        data = recall_data(mns, context, scenario)
        logged = mns.logs(context)
        recording = meshcat.StaticHtml() if meshcat is not None else None
    result = score_recall(data, scenario, learned, class_names)
    behaviours = score_behaviours(
        data, schedule, scenario,
        set(scenario.view_names(trained_only=True)) & set(learned.stsp),
        scenario.repertoire.model().moved_joints())
    if behaviours is not None:
        result["behaviours"] = behaviours
    result["body_part_detector"] = detector_accuracy(
        scenario, learned, data.q_partner,
        {v: row["seen_through"]
         for v, row in result["recall"]["per_view"].items()})
    if signals is not None:
        signals["recall"] = (logged, [(g.start, g.end) for g in data.truth])
    result["recall_wall_s"] = time.perf_counter() - t0
    result["recall_sim_s"] = schedule.end_time
    result["recall_shards"] = len(recall_shards) if sharded else 1
    result["recall_shard_wall_s"] = [p["wall_s"] for p in parts] \
        if sharded else [result["recall_wall_s"]]
    noise_figure(out_dir / "figures" / "recall_noise.png", result["noise"])
    early_figure(out_dir / "figures" / "early_recognition.png",
                 result["early_recognition"]["fractions"])
    if recording is not None:
        write_atomically(out_dir / "recording_recall.html",
                         recording.encode())
    _write_diagram(mns, out_dir, "diagram_recall")
    return result


def recall_only(*, model_path, scenario: Scenario, out_dir,
                meshcat: Meshcat | None = None, realtime_rate: float = 0.0,
                progress: bool = False, workers: int = 1,
                scheduler: str | None = None, plugins=()) -> dict:
    """``mns-drake recall``: the recall phase alone on a saved model
    (sharded over ``workers`` as ``run_recall``)."""
    preflight(scenario)
    out_dir = check_out_dir(out_dir)
    t0 = time.perf_counter()
    learned, names, _ = load_learned(model_path)
    scenario = recall_scenario(scenario, learned)
    signals = {}
    with shards.engine(workers=workers, scheduler=scheduler) as client:
        result = run_recall(scenario=scenario, learned=learned,
                            class_names=names, out_dir=out_dir,
                            meshcat=meshcat, realtime_rate=realtime_rate,
                            progress=progress, signals=signals,
                            model_path=model_path, client=client,
                            plugins=plugins)
    save_signals(out_dir / "signals.npz", signals, scenario.camera.fps)
    return write_report(out_dir, scenario, {
        "model": str(model_path), "model_sha256": model_digest(model_path),
        "timing": {"wall_s": time.perf_counter() - t0,
                   "sim_s": result.pop("recall_sim_s"),
                   "learning_wall_s": 0.0,
                   "recall_wall_s": result.pop("recall_wall_s"),
                   "recall_shards": result.pop("recall_shards"),
                   "recall_shard_wall_s": result.pop("recall_shard_wall_s")},
        **result})


def run_babbling(*, scenario: Scenario, meshcat: Meshcat | None = None,
                 realtime_rate: float = 0.0, progress: bool = False,
                 client=None, plugins=(), beside=None) -> tuple:
    """Babbling before the mirror: STSp and F5 learn. Returns (the phase's
    diagram, its ``BabblingData``, each shard's wall s). With a Dask
    ``client`` (and not in real time) the cameras are split into shards,
    one a worker (``shards.babbling_shards``), and the work ``beside``
    holds is queued behind them; the diagram is then the whole one,
    built, not simulated."""
    schedule = phase_schedule(scenario, "babbling")
    parts = shards.babbling_shards(scenario, shards.n_shards(client)) \
        if client is not None and realtime_rate == 0 else []
    if len(parts) > 1:
        results = shards.run_shards(
            client, "babbling", scenario_yaml=yaml_dump_typed(scenario),
            shards=parts, plugins=plugins, progress=progress, beside=beside)
        mns = BuildMnsDiagram(scenario=scenario, schedule=schedule,
                              phase="babbling")
        return mns, shards.merge_babbling(
            [r["data"] for r in results], mns), [r["wall_s"] for r in results]
    t0 = time.perf_counter()
    mns = BuildMnsDiagram(scenario=scenario, schedule=schedule,
                          phase="babbling", meshcat=meshcat)
    context, snapshots = simulate(
        mns, snapshot_times=snapshot_times(schedule),
        realtime_rate=realtime_rate, progress=progress)
    return (mns, babbling_data(mns, context, snapshots, meshcat),
            [time.perf_counter() - t0])


def run_association(*, scenario: Scenario, learned: Learned,
                    progress: bool = False, client=None, plugins=(),
                    beside=None) -> tuple:
    """The association phase on what babbling ``learned``: STSp and F5
    frozen, PF, STSa and AIP learn. Returns (the phase's diagram, its
    ``AssociationData``, each shard's wall s, the replay's wall s or
    None). With a Dask ``client`` the
    cameras are split into shards as babbling's (the work ``beside``
    holds queued behind them), and the pathways learn in this process
    from what the shards logged (``shards.replay_association``); the
    diagram is then the whole one, built, not simulated."""
    schedule = phase_schedule(scenario, "association")
    parts = shards.babbling_shards(scenario, shards.n_shards(client),
                                   phase="association") \
        if client is not None else []
    mns = BuildMnsDiagram(scenario=scenario, schedule=schedule,
                          phase="association", learned=learned)
    if len(parts) > 1:
        results = shards.run_shards(
            client, "association", scenario_yaml=yaml_dump_typed(scenario),
            shards=parts, learned=learned, plugins=plugins,
            progress=progress, beside=beside)
        t0 = time.perf_counter()
        data = shards.replay_association(results, mns, scenario, learned)
        return (mns, data, [r["wall_s"] for r in results],
                time.perf_counter() - t0)
    t0 = time.perf_counter()
    context, _ = simulate(mns, progress=progress)
    return (mns, association_data(mns, context), [time.perf_counter() - t0],
            None)


def run(*, scenario: Scenario, out_dir, meshcat: Meshcat | None = None,
        realtime_rate: float = 0.0, progress: bool = False,
        workers: int = 1, scheduler: str | None = None,
        plugins=()) -> dict:
    """Runs ``scenario``: babbling, association, recall; writes into
    ``out_dir``. The scenario's diagrams are built and ``out_dir`` checked
    writable before anything is simulated (``preflight.preflight``).

    Files: ``report.json``, ``report.md``, ``model.npz`` (everything
    learned), ``segments.json`` (the ground truth), ``figures/*.png``,
    ``frames/*.png`` (every camera at the end of the first raise, and a
    contact sheet), ``recording.html`` (the Meshcat replay of babbling;
    ``recording_recall.html`` of recall) and ``diagram.dot`` (and
    ``diagram.svg`` where Graphviz is installed; ``diagram_recall.*`` for
    the recall phase). With ``workers`` > 1 (or a ``scheduler``) babbling
    and recall are sharded over a Dask cluster (``shards.py``; the report
    is the one process's but for its timing); ``plugins`` are the modules
    its workers import. Returns the report.
    """
    preflight(scenario)
    out_dir = check_out_dir(out_dir, make=False)
    t_start = time.perf_counter()
    # A run killed midway leaves the last finished one in out_dir whole.
    with written_whole(out_dir) as partial, shards.engine(
            workers=workers, scheduler=scheduler) as client:
        for folder in ("frames", "figures"):
            (partial / folder).mkdir()
        return _run(scenario, partial, meshcat=meshcat or make_meshcat(),
                    realtime_rate=realtime_rate, progress=progress,
                    client=client, plugins=plugins, t_start=t_start)


# The recall phase's timings, moved into the report's.
RECALL_TIMING = ("recall_wall_s", "recall_shards", "recall_shard_wall_s")


def _run(scenario, out_dir, *, meshcat, realtime_rate, progress, client,
         plugins, t_start) -> dict:
    # What only the report reads is done beside the phases: on the
    # cluster, while a worker would wait (shards.Beside).
    beside = shards.Beside(client)
    visibility = beside.submit(_visibility, yaml_dump_typed(scenario))

    # Babbling before the mirror: STSp and F5 learn.
    mns, babbled, babbling_walls = run_babbling(
        scenario=scenario, meshcat=meshcat, realtime_rate=realtime_rate,
        progress=progress, client=client, plugins=plugins, beside=beside)
    schedule = mns.schedule
    babbling_wall_s = time.perf_counter() - t_start
    times, q_sensed, truth = truth_of(babbled.logs["observer.q_sensed"],
                                      schedule, scenario, "observer")
    segments = f5_segments(babbled.f5, q_sensed,
                           scenario.repertoire.model().moved_joints())
    sweep = [beside.submit(vigilance_point, scenario.f5, rho, segments)
             for rho in scenario.f5.sweep_vigilance]
    significance = _significance_figures(beside, babbled, scenario, truth,
                                         times)

    # The association phase: STSp and F5 frozen, PF, STSa and AIP learn.
    t_association = time.perf_counter()
    association, associated, association_walls, replay_s = run_association(
        scenario=scenario, learned=Learned(stsp=babbled.stsp,
                                           f5=babbled.f5.repertoire),
        progress=progress, client=client, plugins=plugins, beside=beside)
    learned = Learned(stsp=babbled.stsp, f5=associated.f5,
                      pf=associated.pf, stsa=associated.stsa,
                      stsa_units=associated.stsa_units, aip=associated.aip)
    association_wall_s = time.perf_counter() - t_association
    segmentation = score_segmentation(babbled.stsp, truth,
                                      visibility.result())
    f5_report = score_f5(babbled.f5, truth, q_sensed, scenario,
                         sweep=[point.result() for point in sweep])
    _babbling_files(out_dir, mns, babbled, scenario, truth, q_sensed,
                    f5_report, significance)
    a_truth = truth_of(associated.logs["observer.q_sensed"],
                       association.schedule, scenario, "observer")[2]
    signals = {"babbling": (babbled.logs, [(g.start, g.end) for g in truth]),
               "association": (associated.logs,
                               [(g.start, g.end) for g in a_truth])}
    learning_wall_s = time.perf_counter() - t_start
    names = {int(c): n for c, n in f5_report["class_names"].items()
             if n is not None}
    save_learned(out_dir, scenario, learned, names, babbled.f5.learned)

    # Recall: a partner performs, every view recalls, the observer imitates.
    recall = run_recall(scenario=scenario, learned=learned,
                        class_names=names, out_dir=out_dir, meshcat=meshcat,
                        realtime_rate=realtime_rate, progress=progress,
                        signals=signals, model_path=out_dir / "model.npz",
                        client=client, plugins=plugins)
    save_signals(out_dir / "signals.npz", signals, scenario.camera.fps)

    return write_report(out_dir, scenario, {
        "model_sha256": model_digest(out_dir / "model.npz"),
        "timing": {"wall_s": time.perf_counter() - t_start,
                   "sim_s": schedule.end_time + association.schedule.end_time
                   + recall.pop("recall_sim_s"),
                   "learning_wall_s": learning_wall_s,
                   "babbling_wall_s": babbling_wall_s,
                   "babbling_sim_s": schedule.end_time,
                   "babbling_shards": len(babbling_walls),
                   "babbling_shard_wall_s": babbling_walls,
                   "association_wall_s": association_wall_s,
                   "association_shards": len(association_walls),
                   "association_shard_wall_s": association_walls,
                   "association_replay_wall_s": replay_s,
                   **{key: recall.pop(key) for key in RECALL_TIMING}},
        "babbling": _babbling_report(babbled, schedule, scenario, times,
                                     q_sensed, truth),
        "segmentation": segmentation,
        "f5": f5_report,
        "association": associated.report,
        **recall,
        "rejected_inputs": _rejected_inputs(babbled),
    })


def _rejected_inputs(babbled) -> dict:
    """The camera frames (per view) and joint-angle frames babbling could
    not use."""
    return {"camera_frames": {view: channel.rejected_frames_
                              for view, channel in babbled.stsp.items()},
            "joint_frames": babbled.f5.rejected_frames}
