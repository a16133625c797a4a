"""The mirror scene: the observer, its mirror twin or a partner, and cameras.

The observer stands on a stand (torso welded to the world). In front of it
stands a demonstrator facing it: in the babbling phase the *twin*, which
moves the mirrored joints and so shows the observer its mirror image
(docs/robot.md, "The mirror"); in the recall phase a
*partner* that performs actions of its own. The observer's head camera "v0"
and every perspective camera are Drake RgbdSensors (``cameras.py``).

Robots move either by PD-controlled actuators of a discrete plant tracking
their commanded state (``motion="pd"``), or kinematically, their commanded
positions drawn directly (``motion="kinematic"``).
"""

from __future__ import annotations

import dataclasses
import pathlib
import xml.etree.ElementTree as ET

import numpy as np
from pydrake.geometry import SceneGraph
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import (
    AddMultibodyPlant,
    MultibodyPlant,
    MultibodyPlantConfig,
)
from pydrake.multibody.tree import PdControllerGains
from pydrake.systems.framework import (
    Diagram,
    DiagramBuilder,
    LeafSystem,
    OutputPort,
)
from pydrake.systems.primitives import MatrixGain, Multiplexer, PassThrough
from pydrake.systems.rendering import MultibodyPositionToGeometryPose
from pydrake.systems.sensors import CameraConfig

from mns_drake.robot.actions import Schedule
from mns_drake.robot.appearance import dressed
from mns_drake.robot.cameras import (
    PERSPECTIVE_RENDERER,
    SELF_RENDERER,
    add_cameras,
)
from mns_drake.robot.darwin_op import (
    JOINT_NAMES,
    NUM_JOINTS,
    URDF_PATH,
    mirror_matrix,
)
from mns_drake.robot.rendering import make_render_engine

TORSO_HEIGHT_M = 0.3417
# The point perspective cameras look at: the demonstrator's chest.
CHEST_HEIGHT_M = 0.33


def _swap_side_colours(text: str) -> str:
    """The URDF with each left link wearing its right twin's colours."""
    ET.register_namespace("drake", "http://drake.mit.edu")
    root = ET.fromstring(text)
    links = {link.get("name"): link for link in root.iter("link")}
    colours = {name: [c.get("rgba") for c in link.iter("color")]
               for name, link in links.items()}
    for name, link in links.items():
        if name[:2] in ("l_", "r_"):
            other = ("r_" if name[0] == "l" else "l_") + name[2:]
            for c, rgba in zip(link.iter("color"), colours[other]):
                c.set("rgba", rgba)
    return ET.tostring(root, encoding="unicode")


def AddDarwinOp(plant: MultibodyPlant, *, name: str, X_WT: RigidTransform,
                renderers=None, mirror_colours: bool = False, urdf=None,
                looks=None):
    """Adds one DARwIn-OP named ``name`` with its torso welded at X_WT.

    With ``renderers``, only those renderers draw its perception geometry.
    With ``mirror_colours`` its left limbs wear the right limbs' colours and
    vice versa, as a mirror image does. ``urdf`` replaces the built-in
    model (a path). ``looks`` (a ``scenario.Partner``) dresses it in
    other colours and scales it (``appearance.dressed``; its own URDF
    in place of ``urdf``).
    """
    if looks is not None and looks.urdf:
        urdf = looks.urdf
    text = pathlib.Path(urdf or URDF_PATH).read_text()
    if mirror_colours:
        text = _swap_side_colours(text)
    if looks is not None:
        text = dressed(text, colours=looks.colours, scale=looks.scale)
    if renderers is not None:
        tags = "".join(f'<drake:accepting_renderer name="{r}"/>'
                       for r in renderers)
        text = text.replace("</visual>", tags + "</visual>")
    (instance,) = Parser(plant).AddModelsFromString(text, "urdf")
    plant.RenameModelInstance(instance, name)
    plant.WeldFrames(plant.world_frame(),
                     plant.GetFrameByName("torso", instance), X_WT)
    return instance


@dataclasses.dataclass(frozen=True)
class JointMap:
    """Reorders one robot's vectors between ROBOTIS order and the plant's.

    ``P_q`` maps the instance's positions (plant order) to ROBOTIS order;
    ``P_u`` maps ROBOTIS order to actuator order (the order of the plant's
    desired-state input).
    """
    P_q: np.ndarray
    P_u: np.ndarray

    @staticmethod
    def Make(plant: MultibodyPlant, instance) -> JointMap:
        P_q = np.zeros((NUM_JOINTS, NUM_JOINTS))
        P_u = np.zeros((NUM_JOINTS, NUM_JOINTS))
        start = _position_start(plant, instance)
        for i, joint_name in enumerate(JOINT_NAMES):
            joint = plant.GetJointByName(joint_name, instance)
            P_q[i, joint.position_start() - start] = 1.0
        for k, a in enumerate(plant.GetJointActuatorIndices(instance)):
            joint_name = plant.get_joint_actuator(a).joint().name()
            P_u[k, JOINT_NAMES.index(joint_name)] = 1.0
        return JointMap(P_q, P_u)

    def state_to_robotis(self) -> np.ndarray:
        """[q; v] of the instance (plant order) -> [q; v] ROBOTIS order."""
        Z = np.zeros_like(self.P_q)
        return np.block([[self.P_q, Z], [Z, self.P_q]])

    def robotis_to_desired_state(self, M=None) -> np.ndarray:
        """[q; v] ROBOTIS -> desired state in actuator order (optionally
        through the joint map M first, e.g. the mirror)."""
        A = self.P_u if M is None else self.P_u @ M
        Z = np.zeros_like(A)
        return np.block([[A, Z], [Z, A]])


class MotorBabbling(LeafSystem):
    """Outputs the commanded joint state of a schedule (ROBOTIS order).

    Output ``desired_state``: [q; v] (40), the schedule's minimum-jerk
    profile at the current time.
    """

    def __init__(self, schedule: Schedule):
        super().__init__()
        self._schedule = schedule
        self.DeclareVectorOutputPort(
            "desired_state", 2 * NUM_JOINTS, self._calc,
            prerequisites_of_calc={self.time_ticket()})

    def _calc(self, context, output):
        q, v = self._schedule.desired_state(context.get_time())
        output.SetFromVector(np.concatenate([q, v]))


class Teacher(LeafSystem):
    """The partner naming the behaviour it shows, in a recall of
    behaviours: output ``taught_behaviour``, [the index in ``names`` of
    the behaviour of the watched chain under way, -1 none], from the
    chain's first primitive until the next chain begins (so that a recall
    reported in the pause after it is still named)."""

    def __init__(self, schedule: Schedule, names):
        super().__init__()
        names = list(names)
        chains = sorted(schedule.chains, key=lambda c: c.first)
        starts = [schedule.chain_span(c)[0] for c in chains]
        self._spans = [
            (t0, t1, names.index(c.behaviour))
            for c, t0, t1 in zip(chains, starts, [*starts[1:], np.inf])
            if c.watched and c.behaviour is not None]
        self.DeclareVectorOutputPort(
            "taught_behaviour", 1, self._calc,
            prerequisites_of_calc={self.time_ticket()})

    def _calc(self, context, output):
        t = context.get_time()
        output.SetAtIndex(0, next((i for t0, t1, i in self._spans
                                   if t0 <= t < t1), -1))


@dataclasses.dataclass
class Scene:
    """What ``AddMirrorScene`` built, for wiring and tests.

    Joint vectors at these ports are in ROBOTIS order. Connect the
    observer's (and the partner's) ``desired_state`` inputs; the twin's
    command is the mirror of the observer's, wired here.
    """
    plant: MultibodyPlant
    scene_graph: SceneGraph
    motion: str
    instances: dict          # "observer" / "twin" / "partner" -> instance
    maps: dict               # robot name -> JointMap
    desired_state: dict      # robot name -> InputPort [q; v] (40), not twin
    q_sensed: dict           # robot name -> OutputPort q (20)
    cameras: dict            # view name -> rgba image OutputPort
    # View name -> label image OutputPort (each pixel the index of the body
    # it shows); only views rendered by a camera of their own.
    label_images: dict = dataclasses.field(default_factory=dict)
    # View name -> rgba image OutputPort of its moving twin camera
    # (MovingViewpoints), for the views given as ``moving``.
    moving_cameras: dict = dataclasses.field(default_factory=dict)
    # ... and the label image OutputPort of that camera.
    moving_label_images: dict = dataclasses.field(default_factory=dict)
    # View name -> depth image OutputPort (ImageDepth32F, metres), of the
    # views with a camera of their own, and of the moving cameras.
    depth_images: dict = dataclasses.field(default_factory=dict)
    moving_depth_images: dict = dataclasses.field(default_factory=dict)
    # The scene graph's geometry queries (what a visualizer draws).
    geometry_query: OutputPort | None = None
    # The sub-diagram that holds the scene, where it is nested in one
    # (its ports are then the sub-diagram's).
    diagram: Diagram | None = None

    def SetPositions(self, root_context, name: str, q: np.ndarray) -> None:
        """Sets robot ``name``'s joint positions (ROBOTIS order, its own
        joints) in a PD scene; in a kinematic scene positions follow the
        commands and there is nothing to set."""
        if self.motion != "pd":
            return
        plant_context = self.plant.GetMyMutableContextFromRoot(root_context)
        self.plant.SetPositions(plant_context, self.instances[name],
                                self.maps[name].P_q.T @ np.asarray(q))


def AddMirrorScene(builder: DiagramBuilder, *, plant_config:
                   MultibodyPlantConfig, motion: str, kp: float, kd: float,
                   mirror_distance_m: float, demonstrator: str,
                   camera: CameraConfig, perspectives, urdf=None,
                   moving=(), variety=None, seed=0, partner=None) -> Scene:
    """Adds the plant, the observer, the demonstrator and every camera.

    ``demonstrator`` is "twin" (the mirror image, babbling phase) or
    "partner" (its own actions, recall phase). Both wear mirrored colours
    (see ``AddDarwinOp``) and move the mirror of their command, so that a
    partner commanded with an action looks as the observer's mirror image
    did while it performed that action. ``perspectives`` are
    ``scenario.Perspective`` records; each named in ``moving`` also has a
    camera whose pose changes every frame within ``variety``
    (``MovingViewpoints``, drawn from ``seed`` and its place in
    ``moving``, which may name perspectives of other shards), in
    ``moving_cameras``. ``partner`` (a ``scenario.Partner``) is how a
    partner looks (default: as the twin).
    """
    if demonstrator not in ("twin", "partner"):
        raise ValueError(f"demonstrator must be 'twin' or 'partner', "
                         f"not {demonstrator!r}")
    plant, scene_graph, instances = _add_robots(
        builder, plant_config=plant_config, motion=motion, kp=kp, kd=kd,
        mirror_distance_m=mirror_distance_m, demonstrator=demonstrator,
        camera=camera, urdf=urdf, partner=partner)
    names = ("observer", demonstrator)
    maps = {n: JointMap.Make(plant, instances[n]) for n in names}
    command, desired_state = _add_commands(builder, demonstrator)
    if motion == "pd":
        q_sensed = _add_pd_drive(builder, plant, instances, maps, command)
    else:
        q_sensed = _add_kinematic_drive(builder, plant, scene_graph,
                                        instances, maps, command)
    cameras, label_images, moving_cameras, moving_labels, depths, \
        moving_depths = add_cameras(
        builder, plant, scene_graph, camera, perspectives,
        observer=instances["observer"],
        target=[2 * mirror_distance_m, 0, CHEST_HEIGHT_M], moving=moving,
        variety=variety, seed=seed)
    return Scene(plant, scene_graph, motion, instances, maps, desired_state,
                 q_sensed, cameras, label_images, moving_cameras,
                 moving_labels, depths, moving_depths,
                 scene_graph.get_query_output_port())


def _add_robots(builder, *, plant_config, motion, kp, kd, mirror_distance_m,
                demonstrator, camera, urdf, partner) -> tuple:
    """(plant, scene graph, name -> model instance): the observer on its
    stand and the demonstrator facing it, the plant finalized, the
    renderers added."""
    X_WO = RigidTransform([0, 0, TORSO_HEIGHT_M])
    X_WD = RigidTransform(RotationMatrix.MakeZRotation(np.pi),
                          [2 * mirror_distance_m, 0, TORSO_HEIGHT_M])
    if motion == "pd":
        plant, scene_graph = AddMultibodyPlant(plant_config, builder)
    else:
        # Kinematic: the plant only holds the kinematics. It is no system of
        # the diagram, so nothing integrates its state.
        scene_graph = builder.AddNamedSystem("scene_graph", SceneGraph())
        plant = MultibodyPlant(0.0)
        plant.RegisterAsSourceForSceneGraph(scene_graph)
    instances = {
        "observer": AddDarwinOp(plant, name="observer", X_WT=X_WO,
                                renderers=[SELF_RENDERER], urdf=urdf),
        demonstrator: AddDarwinOp(
            plant, name=demonstrator, X_WT=X_WD, mirror_colours=True,
            urdf=urdf, looks=partner if demonstrator == "partner" else None)}
    if motion == "pd":
        for a in plant.GetJointActuatorIndices():
            plant.get_joint_actuator(a).set_controller_gains(
                PdControllerGains(p=kp, d=kd))
    plant.Finalize()
    for renderer in (SELF_RENDERER, PERSPECTIVE_RENDERER):
        scene_graph.AddRenderer(renderer, make_render_engine(
            camera.renderer_class or "RenderEngineGl",
            camera.background.rgba[:3]))
    return plant, scene_graph, instances


def _add_commands(builder, demonstrator) -> tuple:
    """({robot: its command port}, {robot: the input that takes it}).

    Each robot's command is [q; v] in ROBOTIS order. The demonstrator
    moves the mirrored joints of its command: the twin's command is the
    observer's own, the partner's its own input, given in the observer's
    convention (a partner "performing RAR90" shows what the mirror showed
    while the observer performed RAR90)."""
    command, desired_state = {}, {}
    observer_command = builder.AddNamedSystem("observer_command",
                                              PassThrough(2 * NUM_JOINTS))
    desired_state["observer"] = observer_command.get_input_port()
    command["observer"] = observer_command.get_output_port()
    M = mirror_matrix()
    Z = np.zeros_like(M)
    mirror = builder.AddNamedSystem(f"{demonstrator}_mirror",
                                    MatrixGain(np.block([[M, Z], [Z, M]])))
    if demonstrator == "twin":
        builder.Connect(command["observer"], mirror.get_input_port())
    else:
        desired_state[demonstrator] = mirror.get_input_port()
    command[demonstrator] = mirror.get_output_port()
    return command, desired_state


def _select_q() -> np.ndarray:
    return np.hstack([np.eye(NUM_JOINTS), np.zeros((NUM_JOINTS,
                                                     NUM_JOINTS))])


def _add_pd_drive(builder, plant, instances, maps, command) -> dict:
    """Each robot's command into its PD-controlled actuators; returns
    {robot: its sensed joint angles (ROBOTIS order)}."""
    q_sensed = {}
    for n, map_ in maps.items():
        to_actuators = builder.AddNamedSystem(
            f"{n}_to_actuators", MatrixGain(map_.robotis_to_desired_state()))
        builder.Connect(command[n], to_actuators.get_input_port())
        builder.Connect(to_actuators.get_output_port(),
                        plant.get_desired_state_input_port(instances[n]))
        sense = builder.AddNamedSystem(
            f"{n}_q_sensed", MatrixGain(_select_q() @ map_.state_to_robotis()))
        builder.Connect(plant.get_state_output_port(instances[n]),
                        sense.get_input_port())
        q_sensed[n] = sense.get_output_port()
    return q_sensed


def _add_kinematic_drive(builder, plant, scene_graph, instances, maps,
                         command) -> dict:
    """Each robot posed at its commanded joint angles (no dynamics);
    returns {robot: its sensed joint angles, the commanded ones}."""
    q_sensed = {}
    mux = builder.AddNamedSystem(
        "kinematic_commands", Multiplexer([2 * NUM_JOINTS] * 2))
    P = np.zeros((plant.num_positions(), 4 * NUM_JOINTS))
    for k, (n, map_) in enumerate(maps.items()):
        builder.Connect(command[n], mux.get_input_port(k))
        start = _position_start(plant, instances[n])
        P[start:start + NUM_JOINTS,
          2 * NUM_JOINTS * k:2 * NUM_JOINTS * k + NUM_JOINTS] = map_.P_q.T
        sense = builder.AddNamedSystem(f"{n}_q_sensed",
                                       MatrixGain(_select_q()))
        builder.Connect(command[n], sense.get_input_port())
        q_sensed[n] = sense.get_output_port()
    positions = builder.AddNamedSystem("kinematic_positions", MatrixGain(P))
    to_pose = builder.AddNamedSystem(
        "kinematic_pose", MultibodyPositionToGeometryPose(plant))
    builder.Connect(mux.get_output_port(), positions.get_input_port())
    builder.Connect(positions.get_output_port(), to_pose.get_input_port())
    builder.Connect(to_pose.get_output_port(),
                    scene_graph.get_source_pose_port(plant.get_source_id()))
    return q_sensed


def _position_start(plant, instance) -> int:
    return min(plant.get_joint(j).position_start()
               for j in plant.GetJointIndices(instance)
               if plant.get_joint(j).num_positions() > 0)


