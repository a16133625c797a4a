"""AIP, the anterior intraparietal area: the view-invariant pathway.

The association layer of a TGAR-AM linking STSa's view-invariant units
with F5's motor classes: while babbling, each pairing STSa learns (its
``learned_pair``: the unit and the motor class seen together) strengthens
the edge unit -> class; in recall, each stream's recalled unit is answered
with the class it is most strongly linked to (``recall_hetero``). Its
memory layer is STSa's: AIP stores no sequences of its own.

Ports
-----
per stream ``s``: input ``unit_<s>`` (STSa's ``recall_<s>``), output
``recall_<s>`` ([recalls so far, motor class (-1: failed), confidence, 1
if failed else 0, the primitive's first and last frames]); input
``learned_pair`` (STSa's, learning only). The answer to one recall is
``motor_class``, which the report reads too.
"""

from __future__ import annotations

import copy

from pydrake.common.value import Value
from pydrake.systems.framework import LeafSystem

from mns_drake.areas.events import LearnedPair, Recall, pack, read, size
from mns_drake.learning.tgar_am import FAILED, TGARAM


class AIP(LeafSystem):
    """AIP (see the module docstring)."""

    def __init__(self, *, streams, period: float, learning: bool,
                 memory: TGARAM | None = None):
        super().__init__()
        self.streams = list(streams)
        self.learning = learning
        self._state_index = self.DeclareAbstractState(
            Value([memory if memory is not None else TGARAM(), 0]))
        self._units = {s: self.DeclareVectorInputPort(f"unit_{s}",
                                                      size(Recall))
                       for s in self.streams}
        self._pairs = self.DeclareVectorInputPort("learned_pair",
                                                  size(LearnedPair))
        if learning:
            self.DeclarePeriodicUnrestrictedUpdateEvent(period, 0.0,
                                                        self._update)
        ticket = {self.abstract_state_ticket(self._state_index)}
        for s in self.streams:
            self.DeclareVectorOutputPort(
                f"recall_{s}", size(Recall),
                lambda c, o, s=s: o.SetFromVector(
                    self._recall(c, s)),
                prerequisites_of_calc=ticket | {
                    self._units[s].ticket()})

    def memory(self, context) -> TGARAM:
        """The learned associations in ``context`` (read only)."""
        return context.get_abstract_state(self._state_index).get_value()[0]

    def _update(self, context, state):
        value = state.get_mutable_abstract_state(self._state_index) \
            .get_mutable_value()
        pair = read(LearnedPair, self._pairs, context)
        if int(pair.count) > value[1]:
            value[1] = int(pair.count)
            value[0] = copy.deepcopy(value[0])
            value[0].associate(int(pair.unit), int(pair.motor_class))

    def motor_class(self, context, unit: int, confidence: float) -> int:
        """The motor class AIP answers for STSa's ``unit`` recalled with
        ``confidence`` (-1: none); the report scores AIP through it."""
        if unit < 0:
            return -1
        c = self.memory(context).recall_hetero(unit)
        return -1 if c is FAILED else int(c)

    def _recall(self, context, s):
        unit = read(Recall, self._units[s], context)
        c = -1 if unit.failed else self.motor_class(
            context, int(unit.response), unit.confidence)
        return pack(Recall, count=unit.count, response=c,
                    confidence=unit.confidence,
                    failed=c < 0 and unit.count > 0, first=unit.first,
                    last=unit.last)
