"""Scenario -> Diagram: the one place the blocks of mns-drake are wired.

``BuildMnsDiagram`` adds, in this order: the mirror scene (plant, robots,
cameras), the motor command sources, the brain (a sub-diagram, ``_Brain``:
STSp and F5, ``_add_senses``, or in an association replay what they
output played back; the pathways PF, STSa and AIP), the signal loggers
and, when given a Meshcat, its visualizer. What the outside may use is
exported with dotted names (``observer.q_sensed``,
``camera.v0.rgba_image``); callers never reach into subsystems for
signals.
"""

from __future__ import annotations

import dataclasses
import fnmatch

import numpy as np
from pydrake.geometry import Meshcat
from pydrake.systems.framework import DiagramBuilder, PortDataType
from pydrake.systems.primitives import LogVectorOutput, Multiplexer

from mns_drake.areas.aip import AIP
from mns_drake.areas.contracts import make_area
from mns_drake.areas.f5 import F5, JointLayout
from mns_drake.areas.pf import PF
from mns_drake.areas.stsa import STSa
from mns_drake.areas.stsp import STSp
from mns_drake.areas.visual_memory import recall_memory
from mns_drake.diagram.phase_types import (
    Learned,
    LoggedSignal,
    MnsDiagram,
    Replay,
    Shard,
    varied_channel,
    varied_views,
)
from mns_drake.diagram.playback import Playback
from mns_drake.diagram.visualization import add_meshcat_visualizer
from mns_drake.perception.body_parts import PARTS
from mns_drake.perception.routing import view_routes
from mns_drake.perception.seen_through import (
    pf_streams,
    stsa_streams,
)
from mns_drake.robot.actions import Schedule
from mns_drake.robot.cameras import ForegroundShare, SaltPepperNoise
from mns_drake.robot.darwin_op import (
    ARM_INDICES,
    JOINT_NAMES,
    NUM_JOINTS,
    URDF_PATH,
    rest_pose,
)
from mns_drake.robot.scene import AddMirrorScene, MotorBabbling, Scene
from mns_drake.robot.urdf import joint_limits
from mns_drake.scenario import Scenario
from mns_drake.seeds import stream

PHASES = ("babbling", "association", "recall")

# The foreground share is a check, not a signal: measured and logged at
# 5 Hz (at 30 Hz it cost 3 % of a run).
SHARE_PERIOD_S = 0.2

# What the pathways read of each STSp (with F5's motor segments): what an
# association shard logs for them to learn from (``pathway_inputs``).
PATHWAY_INPUTS = ("slow_features", "tolerant_slow_features", "last_segment")


def joint_layout(urdf) -> JointLayout:
    """F5's view of the DARwIn-OP of ``urdf``: its 20 joints in ROBOTIS
    order, the arms' among them, and each joint's limits."""
    lower, upper = joint_limits(urdf, JOINT_NAMES)
    return JointLayout(n_joints=NUM_JOINTS, arm=np.asarray(ARM_INDICES),
                       lower=lower, upper=upper)


def area_ports(areas) -> dict:
    """SYSTEM.PORT -> port of every vector output of ``areas``."""
    ports = {}
    for area in areas:
        for i in range(area.num_output_ports()):
            port = area.get_output_port(i)
            if port.get_data_type() == PortDataType.kVectorValued:
                ports[f"{area.get_name()}.{port.get_name()}"] = port
    return ports


@dataclasses.dataclass
class _Senses:
    """What a diagram's scene, frozen or learning STSp and F5 give the
    rest of it."""
    scene: Scene | None
    # View (or noisy stream) name -> its STSp channel (or its playback).
    stsp: dict
    f5: F5 | None
    # The cameras, in the diagram's order.
    views: list
    # Signal name -> port of the scene's signals.
    signals: dict
    # The cameras whose foreground share is logged.
    shared: tuple = ()
    # View -> routing.Route of each perspective (recall), and view -> the
    # channel that reads it (every view's own before recall).
    routes: dict = dataclasses.field(default_factory=dict)
    seen_through: dict = dataclasses.field(default_factory=dict)


class _Brain:
    """The brain's own builder, nested in the whole diagram's as one
    ``brain`` sub-diagram (the areas and their pathways, no scene or
    logging block): a port of the scene enters it through an exported
    input named for what flows (``feed``), and what the rest reads leaves
    it exported under its signal name, SYSTEM.PORT (``export``)."""

    def __init__(self):
        self.builder = DiagramBuilder()
        self._sources = {}          # exported input name -> outer port
        self._exported = {}         # exported output name -> inner port

    def feed(self, outer_port, inner_port, name: str) -> None:
        """``inner_port`` of an area reads ``outer_port`` of the scene,
        through the brain's input ``name``."""
        if name in self._sources:
            if self._sources[name] is not outer_port:
                raise ValueError(f"the brain's input {name!r} is fed twice")
            self.builder.ConnectInput(name, inner_port)
            return
        self.builder.ExportInput(inner_port, name)
        self._sources[name] = outer_port

    def export(self, inner_port, name: str) -> None:
        """``inner_port`` leaves the brain as its output ``name``."""
        if name not in self._exported:
            self.builder.ExportOutput(inner_port, name)
            self._exported[name] = inner_port

    def add_to(self, builder: DiagramBuilder):
        """Builds the brain, adds it to ``builder`` and feeds its inputs."""
        brain = builder.AddNamedSystem("brain", self.builder.Build())
        for name, port in self._sources.items():
            builder.Connect(port, brain.GetInputPort(name))
        return brain


def BuildMnsDiagram(*, scenario: Scenario, schedule: Schedule,
                    phase: str = "babbling", learned: Learned | None = None,
                    meshcat: Meshcat | None = None,
                    shard: Shard | None = None,
                    replay: Replay | None = None) -> MnsDiagram:
    """Builds the diagram of one phase.

    ``babbling``: the observer performs ``schedule`` before its mirror twin;
    STSp (a channel per trained view) and F5 learn. ``association``: it
    babbles again with STSp and F5 frozen (``learned``), while PF and STSa
    memorize what each view sees with F5's motor class, and AIP links
    STSa's units to the classes. ``recall``: the partner performs
    ``schedule`` before every camera (views never trained included); each
    view is recalled on its own (STSp -> STSa -> AIP, and STSp -> PF for
    the self view and its noisy copies), and F5 plays the class PF recalls
    from the self view on the observer's actuators (imitation).

    A ``shard`` builds only its perspectives and noisy streams, and the
    self view if it has it (``distributed/shards.py``); an association
    shard has no pathways, and logs what they would read
    (``pathway_inputs``). An association ``replay`` is the pathways alone,
    fed what the shards logged (``mns_drake/pipeline/association.py``).
    """
    if phase not in PHASES:
        raise ValueError(f"phase must be one of {PHASES}, not {phase!r}")
    if phase != "babbling" and learned is None:
        raise ValueError(f"the {phase} phase needs what babbling learned")
    if shard is not None and phase == "recall" and not shard.self_view:
        raise ValueError("a recall shard has the self view (F5 imitates)")
    if replay is not None and (phase != "association" or shard is not None):
        raise ValueError("only the association phase is replayed, whole")
    builder, brain = DiagramBuilder(), _Brain()

    def area_block(area, shipped, **kwargs):
        # The paper's area, or the block the scenario names in its place.
        return make_area(area, scenario.area_blocks.get(area), shipped,
                         **kwargs)

    period = 1.0 / scenario.camera.fps
    if replay is None:
        senses = _add_senses(builder, brain, scenario, schedule, phase,
                             learned, shard, area_block)
    else:
        senses = _add_playback(brain.builder, replay, period)
    stsp, f5, scene = senses.stsp, senses.f5, senses.scene

    # Add the pathways: PF on the self view, STSa on every view and AIP.
    pf = stsa = aip = None
    if phase == "recall" or (phase == "association" and shard is None):
        pf, stsa, aip = _add_pathways(brain.builder, scenario, phase,
                                      learned, shard, senses, area_block)
    if phase == "recall":
        brain.builder.Connect(pf.GetOutputPort("recall_v0"),
                              f5.GetInputPort("recalled_class"))
        brain.export(f5.GetOutputPort("desired_state"), "f5.desired_state")
    show = meshcat is not None and scene is not None and (
        shard is None or shard.self_view)
    logged = _logged_area_ports(scenario, phase, shard, replay, stsp, f5,
                                pf, stsa, aip)
    for name, port in logged.items():
        brain.export(port, name)
    if show:
        brain.export(stsp["v0"].GetOutputPort("segment_state"),
                     "stsp_v0.segment_state")
        if pf is not None:
            brain.export(pf.GetOutputPort("recall_v0"), "pf.recall_v0")
    brain_system = brain.add_to(builder)
    if phase == "recall":
        builder.Connect(brain_system.GetOutputPort("f5.desired_state"),
                        scene.desired_state["observer"])

    # Add the loggers, sampled at the camera rate.
    loggers = _add_loggers(builder, {**senses.signals, **{
        name: brain_system.GetOutputPort(name) for name in logged}}, period)

    visualizer = None
    if scene is not None:
        # Export what the outside may use.
        for name, port in scene.q_sensed.items():
            builder.ExportOutput(port, f"{name}.q_sensed")
        for view, port in scene.cameras.items():
            builder.ExportOutput(port, f"camera.{view}.rgba_image")
    if show:
        # Meshcat's visualizer (a shard's replay is the self view's).
        visualizer = add_meshcat_visualizer(
            builder, scenario, phase, learned, meshcat, scene,
            brain_system.GetOutputPort("stsp_v0.segment_state"),
            brain_system.GetOutputPort("pf.recall_v0")
            if pf is not None else None, period)

    diagram = builder.Build()
    diagram.set_name(f"mns_{phase}")
    return MnsDiagram(diagram, scene, schedule, phase, loggers, visualizer,
                      stsp, f5, pf, stsa, aip, share_columns=senses.shared,
                      routes=senses.routes, brain=brain_system)


def _logged_area_ports(scenario, phase, shard, replay, stsp, f5, pf, stsa,
                       aip) -> dict:
    """SYSTEM.PORT -> port of the areas' outputs the loggers sample: those
    the scenario asks for, STSp's significance ratios (the figures need
    them) and, in an association shard, what the pathways would read."""
    areas = [pf, stsa, aip] if replay is not None else [
        *stsp.values(), f5, pf, stsa, aip]
    ports = {name: port for name, port in area_ports(
        [a for a in areas if a is not None]).items()
        if any(fnmatch.fnmatchcase(name, pattern)
               for pattern in scenario.log_signals) or port.get_name() in (
                   "significance_ratio", "smoothed_significance_ratio")}
    if phase == "association" and shard is not None:
        ports.update(pathway_inputs(stsp, f5))
    return ports


def pathway_inputs(stsp: dict, f5) -> dict:
    """Signal name -> port of what PF, STSa and AIP read of the frozen
    areas in the association phase (``PATHWAY_INPUTS`` of each STSp, F5's
    motor segments): what an association shard logs for them."""
    ports = {}
    for area in stsp.values():
        for name in PATHWAY_INPUTS:
            if area.HasOutputPort(name):
                ports[f"{area.get_name()}.{name}"] = area.GetOutputPort(name)
    if f5 is not None:
        ports["f5.motor_segment"] = f5.GetOutputPort("motor_segment")
    return ports


def _add_playback(builder, replay: Replay, period: float) -> _Senses:
    # A playback in place of each STSp and of F5, named and ported as
    # they are, so the pathways are wired as in the whole diagram.
    by_system = {}
    for name, signal in replay.signals.items():
        system, port = name.split(".", 1)
        by_system.setdefault(system, {})[port] = signal
    playback = {system: builder.AddNamedSystem(system, Playback(
        signals, period=period)) for system, signals in by_system.items()}
    stsp = {system.removeprefix("stsp_"): p for system, p in playback.items()
            if system.startswith("stsp_")}
    return _Senses(scene=None, stsp=stsp, f5=playback["f5"],
                   views=list(replay.views), signals={},
                   seen_through={v: v for v in replay.views})


def _add_senses(builder, brain: _Brain, scenario, schedule, phase, learned,
                shard, area_block) -> _Senses:
    # Add the mirror scene: both robots and every camera. Views never
    # trained are only rendered in the recall phase.
    demonstrator = "partner" if phase == "recall" else "twin"
    robot = scenario.robot
    self_view = shard is None or shard.self_view
    perspectives = [p for p in scenario.perspectives
                    if (p.trained or phase == "recall")
                    and (shard is None or p.name in shard.views)]
    scene = AddMirrorScene(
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

    # Add the motor commands.
    babbling = builder.AddNamedSystem("motor_babbling",
                                      MotorBabbling(schedule))
    actor = "partner" if phase == "recall" else "observer"
    builder.Connect(babbling.get_output_port(), scene.desired_state[actor])

    # Add an STSp channel per view (frozen after babbling); in the recall
    # phase each perspective is seen through the trained view's STSp its
    # route picks (mns_drake/perception/routing.py), and the self view's noisy
    # copies through v0's.
    period = 1.0 / scenario.camera.fps
    routes = view_routes(scenario, learned, schedule, [
        p.name for p in perspectives]) if phase == "recall" else {}
    seen_through = {"v0": "v0", **{p.name: p.name for p in perspectives},
                    **{v: r.channel for v, r in routes.items()}}
    width, height = scenario.camera.width, scenario.camera.height

    # The label-image values of the demonstrator's body parts (Drake
    # labels each pixel with its body's index), for view-tolerant
    # features that read body parts.
    part_labels = [int(scene.plant.GetBodyByName(
        part, scene.instances[demonstrator]).index()) for part in PARTS]
    body_labels = [int(b) for b in scene.plant.GetBodyIndices(
        scene.instances[demonstrator])]

    def add_stsp(name, image_port, channel_of, config=scenario.stsp, *,
                 label_port=None, depth_port=None, **segmentation):
        channel = None if learned is None else \
            learned.stsp[channel_of].frozen_copy(**segmentation)
        moving = scene.moving_cameras.get(name) if phase == "babbling" \
            else None
        if moving is not None:
            channel = varied_channel(scenario, name)
        on_parts = channel is not None and channel.tolerant_model is not \
            None and channel.tolerant_input == "body_parts"
        # A channel with a part detector learns it while babbling and
        # reads body parts through it, from depth alone, later.
        detector = on_parts and channel.part_detector is not None
        detects = detector and not channel.learning
        ports = {}
        if on_parts and not detects:
            ports["label_image"] = label_port or scene.label_images.get(name)
        if detects:
            ports["depth_image"] = depth_port or scene.depth_images.get(name)
        if moving is not None and on_parts:
            ports["learning_label_image"] = scene.moving_label_images[name]
            if detector:
                ports["learning_depth_image"] = \
                    scene.moving_depth_images[name]
        if None in ports.values():
            raise ValueError(
                f"perspective {name}: STSp {channel_of}'s view-tolerant "
                "features read body parts, and this view has no camera "
                "of its own (an image rotation)")
        area = brain.builder.AddNamedSystem(f"stsp_{name}", area_block(
            "stsp", STSp, config=config, width=width, height=height,
            period=period, view=name, channel=channel,
            learning_image=moving is not None,
            body_part_labels=part_labels if on_parts and not detects
            else None,
            body_labels=body_labels if moving is not None and detector
            else None,
            detect_parts=detects))
        brain.feed(image_port, area.GetInputPort("rgba_image"),
                   f"{name}.rgba_image")
        if moving is not None:
            # Viewpoint variety: the features learn from the moving camera.
            brain.feed(moving, area.GetInputPort("learning_image"),
                       f"{name}_moving.rgba_image")
        for port_name, port in ports.items():
            seen_by = f"{name}_moving" if port_name.startswith(
                "learning_") else name
            brain.feed(port, area.GetInputPort(port_name),
                       f"{seen_by}.{port_name.removeprefix('learning_')}")
        return area

    # The foreground share first: it has every camera render ahead of the
    # areas (see ForegroundShare); moving cameras come after the views.
    # A shard without the self view leaves the head camera out (no STSp,
    # no foreground share), so it is never rendered.
    seen = {v: port for v, port in scene.cameras.items()
            if v != "v0" or self_view}
    shared = {**seen,
              **{f"{v}_moving": port
                 for v, port in scene.moving_cameras.items()}}
    share = builder.AddNamedSystem("foreground_share", ForegroundShare(
        list(shared), width=scenario.camera.width,
        height=scenario.camera.height,
        background_rgba=scenario.camera.background.rgba, period=period,
        stride=max(1, round(SHARE_PERIOD_S / period))))
    for i, port in enumerate(shared.values()):
        builder.Connect(port, share.get_input_port(i))

    # The head camera's frame is read whole (framing_zoom is for the
    # perspectives, whose cameras may come nearer than the one learned
    # from; the head camera never moves), through the self view's filter.
    head = dataclasses.replace(
        scenario.stsp, framing_zoom=1.0,
        median_filter=scenario.stsp.self_view_median_filter)
    stsp = {view: add_stsp(view, port, seen_through[view],
                           head if view == "v0" else scenario.stsp)
            for view, port in seen.items()}
    if phase == "association":
        # Viewpoint variety: what STSa memorizes is seen by the moving
        # camera, through the view's own STSp.
        for view, port in scene.moving_cameras.items():
            stsp[f"{view}_moving"] = add_stsp(
                f"{view}_moving", port, view,
                label_port=scene.moving_label_images[view],
                depth_port=scene.moving_depth_images[view])
    if phase == "recall":
        for k, (name, (density, median)) in enumerate(
                scenario.noise_streams().items()):
            if shard is not None and name not in shard.noise:
                continue            # another shard's (k stays its seed)
            image = scene.cameras["v0"]
            if density > 0:
                noise = builder.AddNamedSystem(f"noise_{name}",
                                               SaltPepperNoise(
                    width=width, height=height, density=density,
                    period=period,
                    seed=stream(scenario.random_seed, "salt_pepper", k)))
                builder.Connect(image, noise.get_input_port())
                image = noise.get_output_port()
            # Denoised: the filter, and the change over more frames; each
            # stream takes its own noise floor off (docs/scenario.md,
            # "Noise").
            half_width = scenario.recall.denoise_change_half_width \
                if median else head.change_half_width
            stsp[name] = add_stsp(
                name, image, "v0", dataclasses.replace(
                    head, median_filter=median, change_half_width=half_width),
                change_half_width=half_width,
                noise_floor_factor=head.noise_floor_factor)

    # Add F5: it learns (babbling) or classifies (association) the
    # primitives the self view's STSp finds, and plays what PF recalls.
    f5 = brain.builder.AddNamedSystem("f5", area_block(
        "f5", F5, config=scenario.f5,
        joints=joint_layout(robot.urdf or URDF_PATH),
        period=period, learning=phase == "babbling",
        repertoire=None if learned is None else learned.f5,
        hold=rest_pose(robot.head_tilt_rad))) if self_view else None
    if f5 is not None:
        brain.feed(scene.q_sensed["observer"], f5.GetInputPort("q_sensed"),
                   "observer.q_sensed")
    if f5 is not None and phase != "recall":
        brain.builder.Connect(stsp["v0"].GetOutputPort("last_segment"),
                              f5.GetInputPort("segment"))

    signals = {
        "observer.q_sensed": scene.q_sensed["observer"],
        f"{demonstrator}.q_sensed": scene.q_sensed[demonstrator],
        "motor_babbling.desired_state": babbling.get_output_port(),
        "cameras.foreground_share": share.get_output_port(),
    }
    return _Senses(scene=scene, stsp=stsp, f5=f5, views=list(scene.cameras),
                   signals=signals, shared=tuple(shared), routes=routes,
                   seen_through=seen_through)


def _add_pathways(builder, scenario, phase, learned, shard, senses,
                  area_block):
    """PF on the self view, STSa on every view and AIP, wired to
    ``senses``' STSp and F5."""
    stsp, f5 = senses.stsp, senses.f5
    period = 1.0 / scenario.camera.fps
    n = scenario.stsp.n_components
    learning = phase == "association"
    stsa = aip = None

    def connect_streams(area, streams, features_of=lambda s: stsp[
            s.features_from].GetOutputPort("slow_features")):
        for s in streams:
            builder.Connect(features_of(s),
                            area.GetInputPort(f"slow_features_{s.name}"))
            builder.Connect(
                stsp[s.segments_from].GetOutputPort("last_segment"),
                area.GetInputPort(f"segment_{s.name}"))
        if learning:
            builder.Connect(f5.GetOutputPort("motor_segment"),
                            area.GetInputPort("motor_segment"))

    # Each noisy copy is cut by its own STSp; the same features cut
    # by the clean self view's segments are a diagnostic beside it.
    noisy = [s for s in scenario.noise_streams() if shard is None
             or s in shard.noise] if phase == "recall" else []
    streams = pf_streams(scenario, noisy)
    pf = builder.AddNamedSystem("pf", area_block(
        "pf", PF, config=scenario.pf, streams=streams, n_features=n,
        period=period, learning=learning,
        memory=recall_memory(learned.pf, scenario.pf)))
    connect_streams(pf, streams)
    if scenario.stsa.enabled:
        views = senses.views
        # A view whose STSp has view-tolerant features (viewpoint
        # variety) is memorized in both sets; what its own classes do
        # not recall, its view-tolerant ones may.
        tolerant = {v for v in views if stsp[v].HasOutputPort(
            "tolerant_slow_features")}
        streams = stsa_streams(scenario, views, tolerant,
                               senses.seen_through)
        stsa = builder.AddNamedSystem("stsa", area_block(
            "stsa", STSa, config=scenario.stsa, streams=streams,
            n_features=n, period=period, learning=learning,
            memory=recall_memory(learned.stsa, scenario.stsa),
            responses=learned.stsa_units))
        # A view's segments are its fixed camera's; with a moving
        # camera (association with viewpoint variety) it is what the
        # view-tolerant classes learn from over those segments, while
        # the view's own classes learn its own camera.
        def stsa_features(s):
            view = s.features_from
            seen = f"{view}_moving" if s.fallback_only \
                and f"{view}_moving" in stsp else view
            return stsp[seen].GetOutputPort(
                "tolerant_slow_features" if s.fallback_only
                else "slow_features")

        connect_streams(stsa, streams, features_of=stsa_features)
        aip = builder.AddNamedSystem("aip", area_block(
            "aip", AIP, streams=views, period=period, learning=learning,
            memory=learned.aip))
        for v in views:
            builder.Connect(stsa.GetOutputPort(f"recall_{v}"),
                            aip.GetInputPort(f"unit_{v}"))
        if learning:
            builder.Connect(stsa.GetOutputPort("learned_pair"),
                            aip.GetInputPort("learned_pair"))
    return pf, stsa, aip


def _add_loggers(builder, signals: dict, period: float) -> dict:
    """Signal name -> ``LoggedSignal`` of ``signals`` (name -> port)."""
    # One logger per rate, its signals stacked by a multiplexer: a logger
    # is a system, and the simulator asks every system for its next event
    # at every plant step (the default run logs over 50 ports).
    rates = {}
    for name, port in signals.items():
        rates.setdefault(SHARE_PERIOD_S if name == "cameras.foreground_share"
                         else period, []).append((name, port))
    loggers = {}
    for publish_period, members in rates.items():
        sizes = [port.size() for _, port in members]
        mux = builder.AddNamedSystem(f"signals every {publish_period:.3g} s",
                                     Multiplexer(sizes))
        for i, (_, port) in enumerate(members):
            builder.Connect(port, mux.get_input_port(i))
        logger = LogVectorOutput(mux.get_output_port(), builder,
                                 publish_period=publish_period)
        logger.set_name(f"log every {publish_period:.3g} s")
        for (name, _), end, size in zip(members, np.cumsum(sizes), sizes):
            loggers[name] = LoggedSignal(logger, slice(end - size, end))
    return loggers

