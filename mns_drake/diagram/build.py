"""Scenario -> Diagram: the one place the blocks of mns-drake are wired.

``BuildMnsDiagram`` adds, in this order: the mirror scene (a sub-diagram,
``scene``: plant, robots, cameras, noise), the motor command source, the
brain (a sub-diagram, ``brain``: STSp and F5, ``add_senses``, or in an
association replay what they output played back; the pathways PF, STSa
and AIP), the signal loggers (a sub-diagram, ``logging``) and, when given
a Meshcat, its visualizer. What the outside may use is
exported with dotted names (``observer.q_sensed``,
``camera.v0.rgba_image``); callers never reach into subsystems for
signals.
"""

from __future__ import annotations

import fnmatch

import numpy as np
from pydrake.geometry import Meshcat
from pydrake.systems.framework import DiagramBuilder, PortDataType
from pydrake.systems.primitives import LogVectorOutput, Multiplexer

from mns_drake.areas.aip import AIP
from mns_drake.areas.behaviours import Behaviours
from mns_drake.areas.contracts import make_area
from mns_drake.areas.pf import PF
from mns_drake.areas.stsa import STSa
from mns_drake.areas.visual_memory import recall_memory
from mns_drake.diagram.nesting import Nested
from mns_drake.diagram.phase_types import (
    Learned,
    LoggedSignal,
    MnsDiagram,
    Replay,
    Shard,
)
from mns_drake.diagram.playback import Playback
from mns_drake.diagram.senses import (
    PHASES,
    SHARE_PERIOD_S,
    Senses,
    add_senses,
    joint_layout,
    nest_scene,
)
from mns_drake.diagram.visualization import add_meshcat_visualizer
from mns_drake.perception.seen_through import pf_streams, stsa_streams
from mns_drake.robot.actions import Schedule
from mns_drake.robot.scene import Teacher
from mns_drake.scenario import Scenario

__all__ = ["PHASES", "BuildMnsDiagram", "area_ports", "joint_layout",
           "pathway_inputs"]

# What the pathways read of each STSp (with F5's motor segments): what an
# association shard logs for them to learn from (``pathway_inputs``).
PATHWAY_INPUTS = ("slow_features", "tolerant_slow_features", "last_segment")


def area_ports(areas) -> dict:
    """SYSTEM.PORT -> port of every vector output of ``areas``."""
    ports = {}
    for area in areas:
        for i in range(area.num_output_ports()):
            port = area.get_output_port(i)
            if port.get_data_type() == PortDataType.kVectorValued:
                ports[f"{area.get_name()}.{port.get_name()}"] = port
    return ports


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
    builder, brain = DiagramBuilder(), Nested("brain")

    def area_block(area, shipped, **kwargs):
        # The paper's area, or the block the scenario names in its place.
        return make_area(area, scenario.area_blocks.get(area), shipped,
                         **kwargs)

    period = 1.0 / scenario.camera.fps
    if replay is None:
        senses = add_senses(builder, brain, scenario, schedule, phase,
                            learned, shard, area_block)
    else:
        senses = _add_playback(brain.builder, replay, period)
    stsp, f5, scene = senses.stsp, senses.f5, senses.scene

    # Add the pathways: PF on the self view, STSa on every view and AIP.
    pf = stsa = aip = None
    if phase == "recall" or (phase == "association" and shard is None):
        pf, stsa, aip = _add_pathways(brain.builder, scenario, phase,
                                      learned, shard, senses, area_block)
    behaviours = None
    if phase == "recall" and scenario.recall.behaviours.names:
        behaviours = _add_behaviours(brain, scenario, schedule, senses, pf,
                                     aip, area_block)
    show = meshcat is not None and scene is not None and (
        shard is None or shard.self_view)
    logged = _logged_area_ports(scenario, phase, shard, replay, stsp, f5,
                                pf, stsa, aip, behaviours)
    scene_system, brain_system = _close_brain(builder, brain, phase, senses,
                                              pf, behaviours, logged, show)

    # Add the loggers, sampled at the camera rate.
    loggers = _add_loggers(builder, {**senses.signals, **{
        name: brain_system.GetOutputPort(name) for name in logged}}, period)
    visualizer = None
    if scene is not None:
        _export_scene(builder, scene, scene_system)
    if show:
        # Meshcat's visualizer (a shard's replay is the self view's).
        visualizer = _visualize(builder, scenario, phase, learned, meshcat,
                                scene_system, brain_system, period)

    diagram = builder.Build()
    diagram.set_name(f"mns_{phase}")
    return MnsDiagram(diagram, scene, schedule, phase, loggers, visualizer,
                      stsp, f5, pf, stsa, aip, share_columns=senses.shared,
                      routes=senses.routes, brain=brain_system,
                      behaviours=behaviours)


def _visualize(builder, scenario, phase, learned, meshcat, scene, brain,
               period):
    """Meshcat's visualizer of the ``scene`` sub-diagram and the markers of
    what the ``brain`` sub-diagram exports of the self view."""
    def exported(name):
        return brain.GetOutputPort(name) if brain.HasOutputPort(name) \
            else None
    return add_meshcat_visualizer(
        builder, scenario, phase, learned, meshcat,
        scene.GetOutputPort("geometry_query"),
        exported("stsp_v0.segment_state"), exported("pf.recall_v0"),
        exported("behaviours.behaviour_v0"), period)


def _close_brain(builder, brain: Nested, phase, senses: Senses, pf,
                 behaviours, logged, show: bool):
    """(the scene's sub-diagram, the brain's): the brain's last wires and
    exported outputs (what is ``logged``, what Meshcat shows if ``show``,
    F5's commands in the recall phase), the scene and the brain built into
    ``builder``, the brain fed from the scene, F5 wired to the observer."""
    stsp, f5 = senses.stsp, senses.f5
    if phase == "recall":
        # F5 imitates each primitive PF recalls of the self view or, in a
        # recall of behaviours, each behaviour named there as a whole.
        if behaviours is None:
            brain.builder.Connect(pf.GetOutputPort("recall_v0"),
                                  f5.GetInputPort("recalled_class"))
        else:
            brain.builder.Connect(behaviours.GetOutputPort("motor_sequence"),
                                  f5.GetInputPort("motor_sequence"))
        brain.export(f5.GetOutputPort("desired_state"), "f5.desired_state")
    for name, port in logged.items():
        brain.export(port, name)
    if show:
        brain.export(stsp["v0"].GetOutputPort("segment_state"),
                     "stsp_v0.segment_state")
        if pf is not None:
            brain.export(pf.GetOutputPort("recall_v0"), "pf.recall_v0")
        if behaviours is not None:
            brain.export(behaviours.GetOutputPort("behaviour_v0"),
                         "behaviours.behaviour_v0")
    scene = None if senses.scene is None else nest_scene(builder, senses,
                                                          brain)
    brain_system = brain.add_to(builder, source=scene)
    if phase == "recall":
        builder.Connect(brain_system.GetOutputPort("f5.desired_state"),
                        scene.GetInputPort("observer.desired_state"))
    return scene, brain_system


def _export_scene(builder, scene, system) -> None:
    """What the outside may use: the robots' sensed joint angles and the
    cameras' images, of the scene's sub-diagram ``system``."""
    for name in scene.q_sensed:
        builder.ExportOutput(system.GetOutputPort(f"{name}.q_sensed"),
                             f"{name}.q_sensed")
    for view in scene.cameras:
        builder.ExportOutput(system.GetOutputPort(f"{view}.rgba_image"),
                             f"camera.{view}.rgba_image")


def _logged_area_ports(scenario, phase, shard, replay, stsp, f5, pf, stsa,
                       aip, behaviours=None) -> dict:
    """SYSTEM.PORT -> port of the areas' outputs the loggers sample: those
    the scenario asks for, STSp's significance ratios (the figures need
    them) and, in an association shard, what the pathways would read."""
    areas = [pf, stsa, aip] if replay is not None else [
        *stsp.values(), f5, pf, stsa, aip, behaviours]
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


def _add_playback(builder, replay: Replay, period: float) -> Senses:
    # A playback in place of each STSp and of F5, named and ported as
    # they are, so the pathways are wired as in the whole diagram.
    by_system = {}
    for name, signal in replay.signals.items():
        system, port = name.split(".", 1)
        by_system.setdefault(system, {})[port] = signal
    playback = {system: builder.AddNamedSystem(system, Playback(
        signals, period=period)) for system, signals in by_system.items()}
    stsp = {s: playback[f"stsp_{s}"] for s in replay.streams
            if f"stsp_{s}" in playback}
    return Senses(scene=None, stsp=stsp, f5=playback["f5"],
                   views=list(replay.views), signals={},
                   seen_through={v: v for v in replay.views})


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


def _add_behaviours(brain: Nested, scenario, schedule, senses, pf, aip,
                    area_block):
    """The behaviour level on every stream the pathways recall (PF's self
    view, AIP's other views), taught by the partner naming what it shows
    (``Teacher``, in the scene)."""
    b, fps = scenario.recall.behaviours, scenario.camera.fps
    streams = {"v0": pf.GetOutputPort("recall_v0")}
    if aip is not None:
        streams.update({v: aip.GetOutputPort(f"recall_{v}")
                        for v in senses.views if v != "v0"})
    # A chain may still grow while its next primitive, begun within the
    # gap, lasts as long as the longest the observer babbled and is
    # reported up to a gap after it ends.
    wait_s = 2 * b.chain_gap_s + max(scenario.babbling.duration_range_s)
    block = brain.builder.AddNamedSystem("behaviours", area_block(
        "behaviours", Behaviours, names=b.names, streams=list(streams),
        period=1.0 / fps, max_gap_frames=int(round(b.chain_gap_s * fps)),
        max_wait_frames=int(round(wait_s * fps))))
    for s, port in streams.items():
        brain.builder.Connect(port, block.GetInputPort(f"recall_{s}"))
    teacher = senses.scene_part.builder.AddNamedSystem(
        "teacher", Teacher(schedule, b.names))
    brain.feed(teacher.get_output_port(),
               block.GetInputPort("taught_behaviour"),
               "teacher.taught_behaviour")
    return block


def _add_loggers(builder, signals: dict, period: float) -> dict:
    """Signal name -> ``LoggedSignal`` of ``signals`` (name -> port), in
    the ``logging`` sub-diagram: an input per signal, named for it."""
    # One logger per rate, its signals stacked by a multiplexer: a logger
    # is a system, and the simulator asks every system for its next event
    # at every plant step.
    rates = {}
    for name, port in signals.items():
        rates.setdefault(SHARE_PERIOD_S if name == "cameras.foreground_share"
                         else period, []).append((name, port))
    logging, loggers = Nested("logging"), {}
    for publish_period, members in rates.items():
        sizes = [port.size() for _, port in members]
        mux = logging.builder.AddNamedSystem(
            f"signals every {publish_period:.3g} s", Multiplexer(sizes))
        for i, (name, port) in enumerate(members):
            logging.feed(port, mux.get_input_port(i), name)
        logger = LogVectorOutput(mux.get_output_port(), logging.builder,
                                 publish_period=publish_period)
        logger.set_name(f"log every {publish_period:.3g} s")
        for (name, _), end, size in zip(members, np.cumsum(sizes), sizes):
            loggers[name] = LoggedSignal(logger, slice(end - size, end))
    logging.add_to(builder)
    return loggers
