"""The event vectors the areas send each other, by field name.

An area reports a completed event (a primitive segmented, a motor segment
classified, a sequence recalled, a pair learned) on a vector port whose
first field counts the events so far: a reader acts when the count grows.
Each vector is a Drake ``namedview``, so code reads ``segment.first``, not
``segment[1]``.
"""

from __future__ import annotations

import fnmatch

import numpy as np
from pydrake.common.containers import namedview

from mns_drake.robot.repertoire import MAX_BEHAVIOUR_PRIMITIVES

# STSp's ``last_segment``: the latest primitive found, frames first..last.
Segment = namedview("Segment", ["count", "first", "last"])
# F5's ``motor_segment``: the latest primitive and its motor class.
MotorSegment = namedview("MotorSegment",
                         ["count", "first", "last", "motor_class"])
# PF's, STSa's and AIP's ``recall_<view>``: the latest recall, its
# response (a motor class or STSa unit, -1 none), its resonance, whether
# it failed explicitly (1) and the frames of the primitive recalled.
Recall = namedview("Recall", ["count", "response", "confidence", "failed",
                              "first", "last"])
# The behaviour level's ``behaviour_<view>``: the latest chain ended, its
# frames, the behaviour it was named (an index, -1 none) and whether the
# teacher named it (1).
NamedChain = namedview("NamedChain",
                      ["count", "first", "last", "behaviour", "taught"])
# The behaviour level's ``motor_sequence``: the latest behaviour named on
# the self view, as the motor classes F5 plays one after another (``length``
# of them; -1 a class not known, and past the length).
MotorSequence = namedview("MotorSequence", ["count", "length", *(
    f"class_{i}" for i in range(MAX_BEHAVIOUR_PRIMITIVES))])
# STSa's ``learned_pair``: the latest unit and the motor class it goes with.
LearnedPair = namedview("LearnedPair", ["count", "unit", "motor_class"])


# Which event vector flows through a port, by fnmatch pattern of its
# signal name (SYSTEM.PORT): ``plot`` names the components by it.
EVENT_PORTS = (("*.last_segment", Segment), ("*.segment", Segment),
               ("*.motor_segment", MotorSegment),
               ("*.learned_pair", LearnedPair), ("*.recall_*", Recall),
               ("*.unit_*", Recall), ("*.recalled_class", Recall),
               ("*.behaviour_*", NamedChain),
               ("*.motor_sequence", MotorSequence))


def event_view(signal: str):
    """The event vector (a namedview) of signal ``signal`` (SYSTEM.PORT),
    None for a signal that is no event."""
    return next((view for pattern, view in EVENT_PORTS
                 if fnmatch.fnmatchcase(signal, pattern)), None)


def size(view) -> int:
    """The port size of an event vector."""
    return len(view.get_fields())


def pack(view, **values) -> np.ndarray:
    """The vector of an event, its fields given by name."""
    return np.array([float(values[f]) for f in view.get_fields()])


def read(view, port, context):
    """The event on ``port`` (a view of a copy), or None if the port is
    unconnected."""
    if not port.HasValue(context):
        return None
    return view(np.array(port.Eval(context), float))
