"""Simulating one phase's diagram: its schedule, the simulator, Meshcat.

``phase_schedule`` draws a phase's schedule from the scenario's seed;
``simulate`` runs a built diagram over it (BLAS on one thread) and returns
the root context, from which the scoring modules read what each area
learned and recalled.
"""

from __future__ import annotations

import cv2
import numpy as np
import tqdm
from pydrake.geometry import Meshcat, MeshcatParams
from pydrake.systems.analysis import Simulator
from threadpoolctl import threadpool_limits

from mns_drake.blas import ONE_BLAS_THREAD
from mns_drake.diagram.phase_types import MnsDiagram
from mns_drake.robot.actions import (
    Schedule,
    make_behaviour_schedule,
    make_schedule,
)
from mns_drake.robot.darwin_op import mirror_matrix, rest_pose
from mns_drake.scenario import Scenario
from mns_drake.seeds import stream


def phase_schedule(scenario: Scenario, phase: str) -> Schedule:
    """The schedule of a phase of ``scenario``, drawn from its seed (each
    phase from its own random stream)."""
    b = {"babbling": scenario.babbling, "association": scenario.association,
         "recall": scenario.recall.schedule}[phase]
    rng = np.random.default_rng(
        stream(scenario.random_seed, f"{phase}_schedule"))
    chains = scenario.recall.behaviours
    if phase == "recall" and chains.names:
        return make_behaviour_schedule(
            names=chains.names, watched=chains.watched,
            repetitions=chains.repetitions,
            unknown_chains=chains.unknown_chains,
            duration_range_s=b.duration_range_s,
            pause_range_s=chains.pause_range_s, rng=rng,
            known=scenario.actions_of(scenario.babbling),
            head_tilt=scenario.robot.head_tilt_rad,
            repertoire=scenario.repertoire.model())
    return make_schedule(labels=scenario.actions_of(b),
                         repetitions=b.repetitions,
                         duration_range_s=b.duration_range_s,
                         pause_range_s=b.pause_range_s,
                         fluid_probability=b.fluid_probability, rng=rng,
                         head_tilt=scenario.robot.head_tilt_rad,
                         repertoire=scenario.repertoire.model())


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
    if scene is None:
        return simulator            # an association replay: no robots
    pose_robots(scene, context, schedule, mns.phase)
    return simulator


def pose_robots(scene, root_context, schedule: Schedule, phase: str) -> None:
    """Poses both robots of ``scene`` where ``schedule`` starts: in babbling
    and association the observer acts and the twin mirrors it; in recall
    the partner acts and the observer stands at rest."""
    q0, _ = schedule.desired_state(0.0)
    actor, other = (("partner", "observer") if phase == "recall"
                    else ("observer", "twin"))
    scene.SetPositions(root_context, actor, q0 if actor == "observer"
                       else mirror_matrix() @ q0)
    scene.SetPositions(root_context, other, mirror_matrix() @ q0
                       if other == "twin" else rest_pose(schedule.head_tilt))


@threadpool_limits.wrap(**ONE_BLAS_THREAD)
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
