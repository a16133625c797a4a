"""Recorded signals played back in a diagram (the association's pathways
learning from what its shards recorded: ``association.py``)."""

from __future__ import annotations

import numpy as np
from pydrake.systems.framework import LeafSystem


class Playback(LeafSystem):
    """Plays recorded vector signals back on output ports of the same
    names: at time t the sample logged at the same step, ``round(t /
    period)`` (each signal's samples at 0, period, 2 period, ...). Written
    by hand: Drake's ``TrajectorySource`` with a zero-order hold picks a
    sample by comparing t with the sample times, which a rounding of
    either can put one step off; the step number cannot be."""

    def __init__(self, signals: dict, *, period: float):
        """``signals``: port name -> (times, values frames x n)."""
        super().__init__()
        self._period = period
        for name, (t, x) in signals.items():
            x = np.asarray(x, float)
            steps = np.rint(np.asarray(t) / period).astype(int)
            if not np.array_equal(steps, np.arange(len(steps))):
                raise ValueError(f"the recorded {name!r} is not sampled at "
                                 f"every step of {period:g} s from 0")
            self.DeclareVectorOutputPort(
                name, x.shape[1],
                lambda c, o, x=x: o.SetFromVector(x[min(
                    len(x) - 1, int(round(c.get_time() / self._period)))]))
