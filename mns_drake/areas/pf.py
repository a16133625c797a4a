"""PF, the inferior parietal area PF: the view-dependent pathway.

A TGAR-AM (``areas/visual_memory.py``) that links the self view's STSp
visual classes with F5's motor classes: learned while the observer watches
itself in the mirror, it recalls the motor class of a primitive seen from
the head camera. Its response is the motor class itself.
"""

from __future__ import annotations

from mns_drake.areas.visual_memory import Stream, VisualMemory


class PF(VisualMemory):
    """PF (see the module docstring). ``streams`` default to the self view
    alone; a noisy copy of it is another stream on v0's features."""

    def __init__(self, config, *, streams=None, **kwargs):
        super().__init__(config, streams=streams or (Stream("v0", "v0"),),
                         **kwargs)

    def _response(self, state, motor_class: int) -> int:
        return motor_class
