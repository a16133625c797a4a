"""The experiment: body babbling in front of the mirror, then its report.

``run(scenario=..., out_dir=...)`` draws the babbling schedule from the
scenario's seed, simulates the observer and its mirror twin while every
camera renders, recovers the ground-truth primitives from the sensed joint
angles, and writes the run's files. The brain areas and the recall phase
join as their issues land.
"""

from __future__ import annotations

import importlib.metadata
import json
import os
import pathlib
import tempfile
import time

import cv2
import numpy as np
from pydrake.common.yaml import yaml_dump_typed
from pydrake.geometry import Meshcat, MeshcatParams
from pydrake.systems.analysis import Simulator

from mns_drake.build import BuildMnsDiagram, MnsDiagram
from mns_drake.robot.actions import Schedule, joint_segments, make_schedule
from mns_drake.robot.darwin_op import mirror_matrix, rest_pose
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
             realtime_rate: float = 0.0):
    """Simulates ``mns`` over its schedule.

    Returns the root context and, per snapshot time, every camera's image
    (view -> H x W x 3 uint8 RGB).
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
    snapshots = []
    for t in sorted(snapshot_times):
        simulator.AdvanceTo(t)
        images = {}
        for view, port in scene.cameras.items():
            image = port.Eval(port.get_system().GetMyContextFromRoot(context))
            images[view] = np.array(image.data[..., :3])
        snapshots.append((t, images))
    simulator.AdvanceTo(schedule.end_time)
    if record and mns.visualizer is not None:
        mns.visualizer.StopRecording()
        mns.visualizer.PublishRecording()
    return context, snapshots


def _write_atomically(path: pathlib.Path, data: bytes) -> None:
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.")
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data)
        os.replace(tmp, path)
    except BaseException:
        os.unlink(tmp)
        raise


def contact_sheet(images: dict) -> np.ndarray:
    """The views side by side, each labelled with its name (RGB)."""
    tiles = []
    for view, image in images.items():
        tile = np.ascontiguousarray(image).copy()
        cv2.putText(tile, view, (3, 12), cv2.FONT_HERSHEY_SIMPLEX, 0.4,
                    (255, 255, 255), 1, cv2.LINE_AA)
        tiles.append(tile)
    return np.hstack(tiles)


def run(*, scenario: Scenario, out_dir, meshcat: Meshcat | None = None,
        realtime_rate: float = 0.0) -> dict:
    """Runs the babbling phase of ``scenario`` and writes into ``out_dir``.

    Files: ``report.json``, ``segments.json`` (the ground truth),
    ``frames/*.png`` (every camera at the end of the first raise, and a
    contact sheet), ``recording.html`` (the Meshcat replay) and
    ``diagram.dot``. Returns the report.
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
                                  realtime_rate=realtime_rate)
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

    # Frames: every camera at the end of the first raise.
    _, images = snapshots[0]
    for view, image in images.items():
        cv2.imwrite(str(out_dir / "frames" / f"{view}.png"),
                    cv2.cvtColor(image, cv2.COLOR_RGB2BGR))
    cv2.imwrite(str(out_dir / "frames" / "contact_sheet.png"),
                cv2.cvtColor(contact_sheet(images), cv2.COLOR_RGB2BGR))

    # The replay and the block diagram.
    _write_atomically(out_dir / "recording.html",
                      meshcat.StaticHtml().encode())
    _write_atomically(out_dir / "diagram.dot",
                      mns.diagram.GetGraphvizString(max_depth=1).encode())

    segments = {"frame_rate_hz": scenario.camera.fps,
                "speed_threshold_rad_s": g.speed_threshold_rad_s,
                "schedule": [{"label": p.label, "t0": p.t0, "t1": p.t1}
                             for p in schedule.primitives],
                "ground_truth": [{"label": s.label, "start": s.start,
                                  "end": s.end} for s in truth]}
    _write_atomically(out_dir / "segments.json",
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
    }
    _write_atomically(out_dir / "report.json",
                      json.dumps(report, indent=1).encode())
    return report
