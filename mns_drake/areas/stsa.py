"""STSa, the anterior superior temporal sulcus: view-invariant units.

A TGAR-AM (``areas/visual_memory.py``) over the STSp streams of every
trained perspective. "The representation of the motor commands is learned
to be associated with all possible visual perspectives": each motor class
founds one unit, and the visual classes of every view in which that class
was seen are linked to it, so a unit answers whichever perspective the
primitive is seen from. Units are numbered in the order they were formed;
the AIP pathway links them back to F5's motor classes.

A perspective never trained has no STSp of its own: its stream is seen
through the STSp of the nearest trained perspective (``build.py``), and
recall searches that view's visual classes.
"""

from __future__ import annotations

from mns_drake.areas.visual_memory import VisualMemory


class STSa(VisualMemory):
    """STSa (see the module docstring)."""

    def _response(self, state, motor_class: int) -> int:
        return state.responses.setdefault(motor_class,
                                          len(state.responses))
