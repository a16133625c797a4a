"""Scenario -> Diagram: the one place the blocks of mns-drake are wired.

``BuildMnsDiagram`` adds, in this order: the mirror scene (plant, robots,
cameras), the motor command sources, the signal loggers and, when given a
Meshcat, its visualizer. What the outside may use is exported with dotted
names (``observer.q_sensed``, ``camera.v0.rgba_image``); callers never reach
into subsystems for signals.
"""

from __future__ import annotations

import dataclasses

import numpy as np
from pydrake.geometry import Meshcat, MeshcatVisualizer, MeshcatVisualizerParams
from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import (
    ConstantVectorSource, LogVectorOutput)

from mns_drake.areas.f5 import F5
from mns_drake.areas.stsp import STSp
from mns_drake.robot.actions import Schedule
from mns_drake.robot.darwin_op import NUM_JOINTS, rest_pose
from mns_drake.robot.scene import (
    AddMirrorScene, ForegroundShare, MotorBabbling, Scene)
from mns_drake.scenario import Scenario

PHASES = ("babbling", "recall")


@dataclasses.dataclass
class MnsDiagram:
    """A built diagram and the handles a run needs."""
    diagram: Diagram
    scene: Scene
    schedule: Schedule
    phase: str
    # Signal name -> logger, sampled at the camera rate.
    loggers: dict
    visualizer: MeshcatVisualizer | None
    # View name -> its STSp channel.
    stsp: dict
    f5: F5 | None

    def log(self, root_context, name: str):
        """(times, values frames x n) of logged signal ``name``."""
        log = self.loggers[name].FindLog(root_context)
        return log.sample_times().copy(), log.data().T.copy()


def BuildMnsDiagram(*, scenario: Scenario, schedule: Schedule,
                    phase: str = "babbling",
                    meshcat: Meshcat | None = None) -> MnsDiagram:
    """Builds the diagram of one phase.

    In the ``babbling`` phase the observer performs ``schedule`` in front of
    its mirror twin; in the ``recall`` phase the partner performs it while
    the observer holds its rest pose (the brain areas that drive it come
    with their issues).
    """
    if phase not in PHASES:
        raise ValueError(f"phase must be one of {PHASES}, not {phase!r}")
    builder = DiagramBuilder()

    # Add the mirror scene: both robots and every camera.
    demonstrator = "twin" if phase == "babbling" else "partner"
    robot = scenario.robot
    scene = AddMirrorScene(
        builder, plant_config=scenario.plant, motion=robot.motion,
        kp=robot.kp, kd=robot.kd, mirror_distance_m=robot.mirror_distance_m,
        demonstrator=demonstrator, camera=scenario.camera,
        perspectives=scenario.perspectives, urdf=robot.urdf or None)

    # Add the motor commands.
    babbling = builder.AddNamedSystem("motor_babbling",
                                      MotorBabbling(schedule))
    actor = "observer" if phase == "babbling" else "partner"
    builder.Connect(babbling.get_output_port(), scene.desired_state[actor])
    if phase == "recall":
        hold = builder.AddNamedSystem("observer_hold", ConstantVectorSource(
            np.concatenate([rest_pose(robot.head_tilt_rad),
                            np.zeros(NUM_JOINTS)])))
        builder.Connect(hold.get_output_port(),
                        scene.desired_state["observer"])

    # Add an STSp channel per view.
    period = 1.0 / scenario.camera.fps
    views = list(scene.cameras)
    stsp = {}
    for view in views:
        stsp[view] = builder.AddNamedSystem(f"stsp_{view}", STSp(
            scenario.stsp, width=scenario.camera.width,
            height=scenario.camera.height, period=period, view=view))
        builder.Connect(scene.cameras[view], stsp[view].get_input_port())

    # Add F5: it learns the primitives that the self view's STSp finds.
    f5 = None
    if phase == "babbling":
        f5 = builder.AddNamedSystem("f5", F5(scenario.f5, period=period))
        builder.Connect(scene.q_sensed["observer"],
                        f5.GetInputPort("q_sensed"))
        builder.Connect(stsp["v0"].GetOutputPort("last_segment"),
                        f5.GetInputPort("segment"))

    # Add the loggers, sampled at the camera rate.
    share = builder.AddNamedSystem("foreground_share", ForegroundShare(
        views, width=scenario.camera.width, height=scenario.camera.height,
        background_rgba=scenario.camera.background.rgba))
    for i, view in enumerate(views):
        builder.Connect(scene.cameras[view], share.get_input_port(i))
    signals = {
        "observer.q_sensed": scene.q_sensed["observer"],
        f"{demonstrator}.q_sensed": scene.q_sensed[demonstrator],
        "motor_babbling.desired_state": babbling.get_output_port(),
        "cameras.foreground_share": share.get_output_port(),
    }
    for view, area in stsp.items():
        for port in ("significance_ratio", "segment_state", "slow_features"):
            signals[f"stsp_{view}.{port}"] = area.GetOutputPort(port)
    if f5 is not None:
        for port in ("active_node", "node_count", "motor_class"):
            signals[f"f5.{port}"] = f5.GetOutputPort(port)
    loggers = {}
    for name, port in signals.items():
        logger = LogVectorOutput(port, builder, publish_period=period)
        logger.set_name(f"log[{name}]")
        loggers[name] = logger

    # Export what the outside may use.
    for name, port in scene.q_sensed.items():
        builder.ExportOutput(port, f"{name}.q_sensed")
    for view, port in scene.cameras.items():
        builder.ExportOutput(port, f"camera.{view}.rgba_image")

    # Add the Meshcat visualizer.
    visualizer = None
    if meshcat is not None:
        params = MeshcatVisualizerParams(
            publish_period=scenario.visualization.publish_period,
            delete_on_initialization_event=(
                scenario.visualization.delete_on_initialization_event))
        visualizer = MeshcatVisualizer.AddToBuilder(
            builder, scene.scene_graph, meshcat, params)

    diagram = builder.Build()
    diagram.set_name(f"mns_{phase}")
    return MnsDiagram(diagram, scene, schedule, phase, loggers, visualizer,
                      stsp, f5)

