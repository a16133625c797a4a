"""What a whole area must offer to be wired in place of the paper's.

``BuildMnsDiagram`` connects each area by port name, and the run reads
what it learned through a few methods; an area block registered from
outside (``plugins.register_area``) is built with the keyword arguments the
shipped area gets and held to the contract those arguments give
(``contract``): its input and output ports by name and size (``None``: an
abstract ``ImageRgba8U``), the methods the run and the scoring call, and
its periodic update: every ``period`` seconds from t = 0, when it learns
or tracks a stream (all but AIP in recall, which only answers its
inputs). Extra ports are allowed. docs/design.md ("Blocks and their
contracts") gives the meaning of each port; the events' layouts are
``areas/events.py``.
"""

from __future__ import annotations

import dataclasses

import numpy as np
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import PortDataType

from mns_drake.areas.events import (
    LearnedPair,
    MotorSegment,
    MotorSequence,
    NamedChain,
    Recall,
    Segment,
    size,
)
from mns_drake.plugins.registry import KINDS, BlockError


@dataclasses.dataclass(frozen=True)
class Port:
    name: str
    # Values; None: an abstract image (ImageRgba8U).
    size: int | None
    meaning: str


@dataclasses.dataclass(frozen=True)
class AreaContract:
    area: str
    inputs: tuple[Port, ...]
    outputs: tuple[Port, ...]
    # Methods the run reads the area through (docs/design.md).
    methods: tuple[str, ...]
    # A periodic update every ``period`` s from t = 0.
    updates: bool
    period: float


def _stsp(config, width, height, period, view="v0", channel=None,
          learning_image=False, body_part_labels=None, body_labels=None,
          detect_parts=False):
    inputs = [Port("rgba_image", None, "the view's camera image")]
    if learning_image:
        inputs.append(Port("learning_image", None,
                           "a moving camera's image, what view-tolerant "
                           "features learn from"))
    if body_part_labels is not None:
        inputs.append(Port("label_image", None,
                           "the view's label image, whose body parts "
                           "view-tolerant features read"))
        if learning_image:
            inputs.append(Port("learning_label_image", None,
                               "the moving camera's label image, whose "
                               "body parts view-tolerant features learn"))
    if body_labels is not None:
        inputs.append(Port("learning_depth_image", None,
                           "the moving camera's depth image, what the "
                           "channel's part detector learns from"))
    if detect_parts:
        inputs.append(Port("depth_image", None,
                           "the view's depth image, where the channel's "
                           "part detector finds body parts"))
    n = config.n_components
    outputs = [
        Port("slow_features", n, "slow features of the frame"),
        Port("significance_ratio", 1, "zeta of Eq 13"),
        Port("smoothed_significance_ratio", 1,
             "zeta smoothed, what segmentation thresholds"),
        Port("segment_state", 1, "0 idle, 1 in a primitive"),
        Port("segment_index", 1, "primitives completed"),
        Port("last_segment", size(Segment),
             "[count, first frame, last frame] of the latest primitive")]
    if learning_image or (channel is not None
                          and channel.tolerant_model is not None):
        outputs.append(Port("tolerant_slow_features",
                            n if channel is None
                            else channel.tolerant_model.n_components,
                            "view-tolerant slow features"))
    return AreaContract("stsp", tuple(inputs), tuple(outputs), ("channel",),
                        True, period)


def _f5(config, joints, period, learning=True, repertoire=None, hold=None,
        memory_s=10.0):
    n = joints.n_joints
    return AreaContract("f5", (
        Port("q_sensed", n, "the observer's sensed joint angles"),
        Port("segment", size(Segment), "STSp v0's last_segment"),
        Port("recalled_class", size(Recall),
             "the class to imitate (PF's recall_v0)"),
        Port("motor_sequence", size(MotorSequence),
             "a behaviour to imitate (the behaviour level's)"),
    ), (
        Port("active_node", 1, "most likely node of the pose (Eq 14)"),
        Port("node_count", 1, "nodes over all classes"),
        Port("motor_class", 1, "class of the last primitive"),
        Port("class_count", 1, "motor classes"),
        Port("motor_segment", size(MotorSegment),
             "[count, first, last, motor class] of the latest primitive"),
        Port("desired_state", 2 * n, "[q; v] to imitate with"),
    ), ("state",), True, period)


def _visual_memory(area, methods):
    def contract(config, streams, n_features, period, learning, memory=None,
                 responses=None, **_):
        inputs = []
        for s in streams:
            inputs += [Port(f"slow_features_{s.name}",
                            s.width(n_features),
                            "the stream's slow features"),
                       Port(f"segment_{s.name}", size(Segment),
                            "the stream's last_segment")]
        inputs.append(Port("motor_segment", size(MotorSegment),
                           "F5's motor_segment (learning)"))
        outputs = [Port(f"recall_{s.name}", size(Recall),
                        "[count, response, confidence, failed, first, "
                        "last] of the stream's latest recall")
                   for s in streams if not s.fallback_only]
        outputs.append(Port("learned_pair", size(LearnedPair),
                            "[count, response, motor class] of the latest "
                            "pair learned"))
        return AreaContract(area, tuple(inputs), tuple(outputs), methods,
                            True, period)
    return contract


def _aip(streams, period, learning, memory=None):
    return AreaContract("aip", tuple(
        Port(f"unit_{s}", size(Recall), "STSa's recall of the stream")
        for s in streams) + (
        Port("learned_pair", size(LearnedPair),
             "STSa's learned_pair (learning)"),), tuple(
        Port(f"recall_{s}", size(Recall),
             "[count, motor class, confidence, failed, first, last] "
             "of the stream")
        for s in streams), ("memory", "motor_class"), learning, period)


def _behaviours(names, streams, period, max_gap_frames, max_wait_frames,
                max_failed=1):
    return AreaContract("behaviours", tuple(
        Port(f"recall_{s}", size(Recall), "PF's or AIP's recall of the "
             "stream") for s in streams) + (
        Port("taught_behaviour", 1, "the teacher's [behaviour named, -1 "
             "none]"),), tuple(
        Port(f"behaviour_{s}", size(NamedChain),
             "[count, first, last, behaviour, taught] of the stream's "
             "latest chain") for s in streams) + tuple(
        Port("motor_sequence", size(MotorSequence),
             "[count, length, classes] of the self view's latest behaviour")
        for s in streams if s == "v0"), ("named",), True, period)


_CONTRACTS = {"stsp": _stsp, "f5": _f5,
              "pf": _visual_memory("pf", ("state", "labels_of")),
              "stsa": _visual_memory("stsa", ("state",)), "aip": _aip,
              "behaviours": _behaviours}


def contract(area: str, kwargs: dict) -> AreaContract:
    """The contract of ``area`` built with the constructor ``kwargs``."""
    return _CONTRACTS[area](**kwargs)


def _sizes(ports) -> dict:
    """Port name -> size (None: abstract)."""
    return {p.get_name(): None if p.get_data_type() ==
            PortDataType.kAbstractValued else p.size() for p in ports}


def _updates_in(system, period: float, n_periods: int) -> int:
    """Updates the system alone makes over ``n_periods`` periods, its
    inputs fixed at zero (a blank image)."""
    context = system.CreateDefaultContext()
    for i in range(system.num_input_ports()):
        port = system.get_input_port(i)
        port.FixValue(context, port.Allocate() if port.get_data_type() ==
                      PortDataType.kAbstractValued else np.zeros(port.size()))
    simulator = Simulator(system, context)
    simulator.AdvanceTo((n_periods - 0.5) * period)
    return (simulator.get_num_unrestricted_updates()
            + simulator.get_num_discrete_updates())


def check_area(name: str, system, c: AreaContract) -> None:
    """Holds area block ``name`` to contract ``c``; raises ``BlockError``
    naming the block and the first thing missing or wrong."""
    where = f"{KINDS[c.area]} '{name}' ({type(system).__name__})"
    inputs = _sizes(system.get_input_port(i)
                    for i in range(system.num_input_ports()))
    outputs = _sizes(system.get_output_port(i)
                     for i in range(system.num_output_ports()))
    for kind, wanted, have in (("input", c.inputs, inputs),
                               ("output", c.outputs, outputs)):
        for port in wanted:
            if port.name not in have:
                raise BlockError(f"{where} lacks the {kind} port "
                                 f"'{port.name}' ({port.meaning})")
            if have[port.name] != port.size:
                got, want = (("an image" if s is None else f"size {s}")
                             for s in (have[port.name], port.size))
                raise BlockError(f"{where}: {kind} port '{port.name}' has "
                                 f"{got}, not {want}")
    missing = [m for m in c.methods if not callable(getattr(system, m, None))]
    if missing:
        raise BlockError(f"{where} lacks the method "
                         f"{', '.join(missing)}")
    try:
        n = _updates_in(system, c.period, 3)
    except Exception as e:                  # noqa: BLE001 - named
        raise BlockError(f"{where} fails on zero inputs: "
                         f"{type(e).__name__}: {e}") from None
    want = 3 if c.updates else 0
    if n != want:
        raise BlockError(
            f"{where} made {n} state updates in its first 3 periods "
            f"({c.period:.4g} s), not {want}: "
            + ("it must update periodically from t = 0" if c.updates
               else "it must only answer its inputs here"))


def make_area(area: str, block, shipped: type, **kwargs):
    """The ``area`` system: the shipped class given ``kwargs``, or, with a
    ``block`` (the scenario's ``area_blocks`` entry), that registered block
    held to its contract (checked on a copy, so that the one returned has
    run nothing)."""
    if block is None:
        return shipped(**kwargs)
    from mns_drake.plugins.registry import make_block
    field = f"area_blocks.{area}"

    def make():
        return make_block(area, block.name, block.settings, field=field,
                          **kwargs)
    check_area(block.name, make(), contract(area, kwargs))
    return make()


__all__ = ["AreaContract", "Port", "check_area", "contract", "make_area"]
