"""The senses of a phase's diagram: the mirror scene (robots, cameras,
noise, the foreground share; the ``scene`` sub-diagram), the motor
commands, and the areas that read it first, STSp (a channel per camera or
noisy copy) and F5, added to the ``brain`` sub-diagram. ``add_senses`` is what
``BuildMnsDiagram`` calls; the pathways come after (``build.py``)."""

from __future__ import annotations

import dataclasses

from mns_drake.areas.f5 import F5, JointLayout
from mns_drake.areas.stsp import STSp
from mns_drake.diagram.nesting import Nested
from mns_drake.diagram.phase_types import varied_channel, varied_views
from mns_drake.perception.body_parts import PARTS
from mns_drake.perception.routing import view_routes
from mns_drake.robot.actions import TABLE1
from mns_drake.robot.cameras import ForegroundShare, SaltPepperNoise
from mns_drake.robot.darwin_op import (
    JOINT_NAMES,
    NUM_JOINTS,
    URDF_PATH,
    rest_pose,
)
from mns_drake.robot.repertoire import Repertoire
from mns_drake.robot.scene import AddMirrorScene, MotorBabbling, Scene
from mns_drake.robot.urdf import joint_limits
from mns_drake.seeds import stream

PHASES = ("babbling", "association", "recall")

# The foreground share is a check, not a signal: measured and logged at
# 5 Hz, which costs next to nothing (docs/performance.md).
SHARE_PERIOD_S = 0.2


def joint_layout(urdf, repertoire: Repertoire = TABLE1) -> JointLayout:
    """F5's view of the DARwIn-OP of ``urdf``: its 20 joints in ROBOTIS
    order, those ``repertoire`` moves among them, and each joint's
    limits."""
    lower, upper = joint_limits(urdf, JOINT_NAMES)
    return JointLayout(n_joints=NUM_JOINTS, arm=repertoire.moved_joints(),
                       lower=lower, upper=upper)


@dataclasses.dataclass
class Senses:
    """What a diagram's scene, frozen or learning STSp and F5 give the
    rest of it."""
    scene: Scene | None
    # View (or noisy stream) name -> its STSp channel (or its playback).
    stsp: dict
    f5: F5 | None
    # The cameras, in the diagram's order.
    views: list
    # Signal name -> port of the signals logged outside the brain (the
    # motor commands; the scene's, once it is built).
    signals: dict
    # The cameras whose foreground share is logged.
    shared: tuple = ()
    # View -> routing.Route of each perspective (recall), and view -> the
    # channel that reads it (every view's own before recall).
    routes: dict = dataclasses.field(default_factory=dict)
    seen_through: dict = dataclasses.field(default_factory=dict)
    # The scene's sub-diagram, until built (``nest_scene``), its signals
    # (name -> port inside it), and the robot the motor commands move.
    scene_part: Nested | None = None
    scene_signals: dict = dataclasses.field(default_factory=dict)
    actor: str = "observer"


def add_senses(builder, brain, scenario, schedule, phase, learned, shard,
               area_block) -> Senses:
    """The scene (in ``Senses.scene_part``, built by ``nest_scene``) and
    the motor commands in ``builder``; STSp and F5 in ``brain``, fed from
    the scene."""
    demonstrator = "partner" if phase == "recall" else "twin"
    perspectives = [p for p in scenario.perspectives
                    if (p.trained or phase == "recall")
                    and (shard is None or p.name in shard.views)]
    # A shard without the self view leaves the head camera out (no STSp,
    # no foreground share), so it is never rendered.
    self_view = shard is None or shard.self_view
    part = Nested("scene")
    scene = _add_mirror_scene(part.builder, scenario, phase, demonstrator,
                              perspectives)
    noisy = _add_noise(part.builder, scenario, shard,
                       scene.cameras["v0"]) if phase == "recall" else {}
    seen = {v: port for v, port in scene.cameras.items()
            if v != "v0" or self_view}
    # The foreground share first: it has every camera render ahead of the
    # areas (see ForegroundShare).
    share, shared = _add_foreground_share(part.builder, scenario, scene,
                                          seen)
    babbling = builder.AddNamedSystem("motor_babbling",
                                      MotorBabbling(schedule))

    # In the recall phase each perspective is seen through the trained
    # view's STSp its route picks (perception/routing.py), and the self
    # view's noisy copies through v0's.
    routes = view_routes(scenario, learned, schedule, [
        p.name for p in perspectives]) if phase == "recall" else {}
    seen_through = {"v0": "v0", **{p.name: p.name for p in perspectives},
                    **{v: r.channel for v, r in routes.items()}}
    channels = _StspChannels(brain, scenario, phase, learned, scene,
                             demonstrator, area_block)
    stsp = _add_channels(channels, scenario, phase, shard, scene, seen,
                         seen_through, noisy)
    f5 = _add_f5(brain, scenario, phase, learned, scene, stsp,
                 area_block) if self_view else None
    scene_signals = {
        "observer.q_sensed": scene.q_sensed["observer"],
        f"{demonstrator}.q_sensed": scene.q_sensed[demonstrator],
        "cameras.foreground_share": share.get_output_port(),
    }
    return Senses(scene=scene, stsp=stsp, f5=f5, views=list(scene.cameras),
                  signals={"motor_babbling.desired_state":
                           babbling.get_output_port()},
                  shared=tuple(shared), routes=routes,
                  seen_through=seen_through, scene_part=part,
                  scene_signals=scene_signals,
                  actor="partner" if phase == "recall" else "observer")


def nest_scene(builder, senses: Senses, brain: Nested):
    """Builds the scene sub-diagram into ``builder`` and returns it: its
    outputs what ``brain`` is fed (under the names the brain reads them
    by), the scene's signals, every camera's colour image and the geometry
    queries; its inputs each robot's ``ROBOT.desired_state``, the actor's
    wired to the motor commands. The ``Senses`` then read its ports."""
    part, scene = senses.scene_part, senses.scene
    for name, port in [*brain.sources(), *senses.scene_signals.items()]:
        part.export(port, name)
    for view, port in scene.cameras.items():
        part.export(port, f"{view}.rgba_image")
    part.export(scene.geometry_query, "geometry_query")
    for robot, port in scene.desired_state.items():
        part.builder.ExportInput(port, f"{robot}.desired_state")
    system = part.add_to(builder)
    builder.Connect(senses.signals["motor_babbling.desired_state"],
                    system.GetInputPort(f"{senses.actor}.desired_state"))
    senses.signals = {**{name: system.GetOutputPort(name)
                         for name in senses.scene_signals}, **senses.signals}
    scene.diagram = system
    return system


def _add_mirror_scene(builder, scenario, phase, demonstrator,
                      perspectives) -> Scene:
    """Both robots and every camera (views never trained only in the
    recall phase)."""
    robot = scenario.robot
    return AddMirrorScene(
        builder, plant_config=scenario.plant, motion=robot.motion,
        kp=robot.kp, kd=robot.kd, mirror_distance_m=robot.mirror_distance_m,
        demonstrator=demonstrator, camera=scenario.camera,
        perspectives=perspectives, urdf=robot.urdf or None,
        # Of the whole scenario: a moving camera's draws are its place in
        # this list, the same in every shard.
        moving=varied_views(scenario, phase),
        variety=scenario.viewpoint_variety,
        seed=stream(scenario.random_seed, "moving_viewpoints",
                    PHASES.index(phase)), partner=scenario.recall.partner)


def _add_foreground_share(builder, scenario, scene, seen) -> tuple:
    """(the ForegroundShare, the cameras it reads: the views ``seen``,
    then the moving cameras)."""
    period = 1.0 / scenario.camera.fps
    shared = {**seen, **{f"{v}_moving": port
                         for v, port in scene.moving_cameras.items()}}
    share = builder.AddNamedSystem("foreground_share", ForegroundShare(
        list(shared), width=scenario.camera.width,
        height=scenario.camera.height,
        background_rgba=scenario.camera.background.rgba, period=period,
        stride=max(1, round(SHARE_PERIOD_S / period))))
    for i, port in enumerate(shared.values()):
        builder.Connect(port, share.get_input_port(i))
    return share, shared


class _StspChannels:
    """Adds STSp channels to the brain, each fed from the scene: a
    camera's colour image, and the label or depth image or moving camera
    its view-tolerant features read."""

    def __init__(self, brain, scenario, phase, learned, scene, demonstrator,
                 area_block):
        self._brain, self._scenario, self._phase = brain, scenario, phase
        self._learned, self._scene = learned, scene
        self._area_block = area_block
        # The label-image values of the demonstrator's body parts (Drake
        # labels each pixel with its body's index), for view-tolerant
        # features that read body parts.
        instance = scene.instances[demonstrator]
        self._part_labels = [int(scene.plant.GetBodyByName(
            part, instance).index()) for part in PARTS]
        self._body_labels = [int(b) for b in
                             scene.plant.GetBodyIndices(instance)]

    def add(self, name, image_port, channel_of, config, *, label_port=None,
            depth_port=None, **segmentation):
        """The STSp of stream ``name`` reading ``image_port`` with channel
        ``channel_of``'s learned features (a new channel while babbling
        with a moving camera)."""
        scenario, scene = self._scenario, self._scene
        channel = None if self._learned is None else \
            self._learned.stsp[channel_of].frozen_copy(**segmentation)
        moving = scene.moving_cameras.get(name) \
            if self._phase == "babbling" else None
        if moving is not None:
            channel = varied_channel(scenario, name)
        ports, on_parts, detector = self._part_ports(
            name, channel, moving is not None, label_port, depth_port)
        if None in [port for port, _ in ports.values()]:
            raise ValueError(
                f"perspective {name}: STSp {channel_of}'s view-tolerant "
                "features read body parts, and this view has no camera "
                "of its own (an image rotation)")
        detects = detector and not channel.learning
        camera = scenario.camera
        area = self._brain.builder.AddNamedSystem(
            f"stsp_{name}", self._area_block(
                "stsp", STSp, config=config, width=camera.width,
                height=camera.height, period=1.0 / camera.fps, view=name,
                channel=channel, learning_image=moving is not None,
                body_part_labels=self._part_labels
                if on_parts and not detects else None,
                body_labels=self._body_labels
                if moving is not None and detector else None,
                detect_parts=detects))
        self._brain.feed(image_port, area.GetInputPort("rgba_image"),
                         f"{name}.rgba_image")
        if moving is not None:
            # Viewpoint variety: the features learn from the moving camera.
            self._brain.feed(moving, area.GetInputPort("learning_image"),
                             f"{name}_moving.rgba_image")
        for port_name, (port, flows) in ports.items():
            self._brain.feed(port, area.GetInputPort(port_name), flows)
        return area

    def _part_ports(self, name, channel, moving, label_port, depth_port):
        """(STSp input -> (the scene's port, the brain's input it enters
        by), whether its view-tolerant features read body parts, whether
        it has a part detector)."""
        scene = self._scene
        on_parts = channel is not None and channel.tolerant_model is not \
            None and channel.tolerant_input == "body_parts"
        # A channel with a part detector learns it while babbling and
        # reads body parts through it, from depth alone, later.
        detector = on_parts and channel.part_detector is not None
        detects = detector and not channel.learning
        ports = {}
        if on_parts and not detects:
            ports["label_image"] = (label_port or scene.label_images.get(
                name), f"{name}.label_image")
        if detects:
            ports["depth_image"] = (depth_port or scene.depth_images.get(
                name), f"{name}.depth_image")
        if moving and on_parts:
            ports["learning_label_image"] = (
                scene.moving_label_images[name], f"{name}_moving.label_image")
            if detector:
                ports["learning_depth_image"] = (
                    scene.moving_depth_images[name],
                    f"{name}_moving.depth_image")
        return ports, on_parts, detector


def _head_config(scenario):
    """The head camera's STSp settings: its frame read whole
    (framing_zoom is for the perspectives, whose cameras may come nearer
    than the one learned from; the head camera never moves), through the
    self view's filter."""
    return dataclasses.replace(
        scenario.stsp, framing_zoom=1.0,
        median_filter=scenario.stsp.self_view_median_filter)


def _add_channels(channels, scenario, phase, shard, scene, seen,
                  seen_through, noisy) -> dict:
    """Stream -> STSp: a channel per view ``seen`` (frozen after
    babbling), read through ``seen_through``'s; in the association phase
    the moving cameras', in the recall phase the self view's noisy copies
(``noisy``: stream -> its noisy image, where it adds noise)."""
    head = _head_config(scenario)
    stsp = {view: channels.add(view, port, seen_through[view],
                               head if view == "v0" else scenario.stsp)
            for view, port in seen.items()}
    if phase == "association":
        # Viewpoint variety: what STSa memorizes is seen by the moving
        # camera, through the view's own STSp.
        for view, port in scene.moving_cameras.items():
            stsp[f"{view}_moving"] = channels.add(
                f"{view}_moving", port, view, scenario.stsp,
                label_port=scene.moving_label_images[view],
                depth_port=scene.moving_depth_images[view])
    if phase == "recall":
        stsp.update(_add_noisy_channels(channels, scenario, shard, scene,
                                        head, noisy))
    return stsp


def _add_noise(builder, scenario, shard, image) -> dict:
    """Noisy stream -> the salt-and-pepper noise block's port on the head
    camera's ``image``, for this shard's streams that add noise."""
    camera = scenario.camera
    noisy = {}
    for k, (name, (density, _)) in enumerate(
            scenario.noise_streams().items()):
        if density == 0 or shard is not None and name not in shard.noise:
            continue            # no noise, or another shard's (k its seed)
        noise = builder.AddNamedSystem(f"noise_{name}", SaltPepperNoise(
            width=camera.width, height=camera.height, density=density,
            period=1.0 / camera.fps,
            seed=stream(scenario.random_seed, "salt_pepper", k)))
        builder.Connect(image, noise.get_input_port())
        noisy[name] = noise.get_output_port()
    return noisy


def _add_noisy_channels(channels, scenario, shard, scene, head,
                        noisy) -> dict:
    """Stream -> STSp of each noisy copy of the self view (this shard's):
    the ``noisy`` head camera images, and the denoised ones."""
    stsp = {}
    for name, (_, median) in scenario.noise_streams().items():
        if shard is not None and name not in shard.noise:
            continue            # another shard's
        # Denoised: the filter, and the change over more frames; each
        # stream takes its own noise floor off (docs/scenario.md, "Noise").
        half_width = scenario.recall.denoise_change_half_width \
            if median else head.change_half_width
        stsp[name] = channels.add(
            name, noisy.get(name, scene.cameras["v0"]), "v0",
            dataclasses.replace(head, median_filter=median,
                                change_half_width=half_width),
            change_half_width=half_width,
            noise_floor_factor=head.noise_floor_factor)
    return stsp


def _add_f5(brain, scenario, phase, learned, scene, stsp, area_block):
    """F5 in the brain: it learns (babbling) or classifies (association)
    the primitives the self view's STSp finds, and plays what PF
    recalls."""
    robot = scenario.robot
    f5 = brain.builder.AddNamedSystem("f5", area_block(
        "f5", F5, config=scenario.f5,
        joints=joint_layout(robot.urdf or URDF_PATH,
                            scenario.repertoire.model()),
        period=1.0 / scenario.camera.fps, learning=phase == "babbling",
        repertoire=None if learned is None else learned.f5,
        hold=rest_pose(robot.head_tilt_rad)))
    brain.feed(scene.q_sensed["observer"], f5.GetInputPort("q_sensed"),
               "observer.q_sensed")
    if phase != "recall":
        brain.builder.Connect(stsp["v0"].GetOutputPort("last_segment"),
                              f5.GetInputPort("segment"))
    return f5
