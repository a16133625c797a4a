"""What the association phase leaves behind, simulated whole or in shards.

In the association phase the observer babbles again with STSp and F5
frozen, while PF, STSa and AIP learn from what every view sees with F5's
motor class. The frozen areas read only their own camera (STSp) or the
joint angles (F5), so their outputs can be computed in shards, a share of
the cameras each, like babbling's (``shards.py``); the learning areas
read every view at once (STSa numbers its units in the order they form
across views, AIP links the newest of them each step), so they learn in
one process, from what the shards recorded (``playback.Playback``): the
diagram of the pathways alone (``build.BuildMnsDiagram`` with a
``phase_types.Replay``).

What the learning areas read at a step is what a logger records at the
same step (a periodic publish is dispatched before the updates of its
time), so the replayed pathways see, step by step, the inputs of the one
process and learn what it learns (``tests/test_shards.py``).
``AssociationData`` is what the rest of a run reads of the phase, either
way.
"""

from __future__ import annotations

import dataclasses

from mns_drake.learning.motor_classes import MotorClasses
from mns_drake.learning.tgar_am import TGARAM
from mns_drake.outputs.scoring.motor import score_association


@dataclasses.dataclass
class AssociationData:
    """What the association diagram (or its shards and pathways) learned
    and logged."""
    pf: TGARAM
    stsa: TGARAM | None
    # STSa: motor class -> view-invariant unit.
    stsa_units: dict
    aip: TGARAM | None
    # F5 as the phase left it (frozen: its repertoire reads, not learns).
    f5: MotorClasses
    # The report's "association" part (``scoring.motor.score_association``).
    report: dict
    # Logged signal -> (times, values frames x n).
    logs: dict


def association_data(mns, context, *, f5: MotorClasses | None = None,
                     logs: dict | None = None) -> AssociationData:
    """What ``mns`` (the association diagram, or its pathways replayed)
    learned and logged in ``context``; ``f5`` and ``logs`` where the
    diagram does not have them (the replay: its shards')."""
    memories = mns.memories(context)
    if f5 is None:
        f5 = mns.f5.state(mns.f5.GetMyContextFromRoot(context)).repertoire
    return AssociationData(
        **memories, f5=f5, report=score_association(mns, context),
        logs=logs if logs is not None else mns.logs(context))
