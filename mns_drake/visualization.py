"""Meshcat markers of what the brain areas do, live and in the replay.

Over the demonstrator's head: a sphere that is grey while the self view's
STSp is idle and green while it reports a primitive under way
(``segment_state``), and, in the recall phase, a cube in the colour of the
motor class PF last recalled (black: recall failed). Each change is sent
live and written into Meshcat's recording, so ``recording*.html`` replays
it.
"""

from __future__ import annotations

import colorsys

import numpy as np
from pydrake.geometry import Box, Meshcat, Rgba, Sphere
from pydrake.math import RigidTransform
from pydrake.systems.framework import LeafSystem

PREFIX = "/mns_markers"


def class_colour(c: int) -> Rgba:
    """A distinct colour per motor class (golden-angle hues)."""
    r, g, b = colorsys.hsv_to_rgb((0.618034 * c) % 1.0, 0.85, 0.95)
    return Rgba(r, g, b, 1.0)


class AreaMarkers(LeafSystem):
    """See the module docstring. Inputs ``segment_state`` (STSp's) and,
    optionally, ``recall`` (a pathway's [count, class, confidence,
    failed])."""

    def __init__(self, meshcat: Meshcat, *, position, n_classes: int,
                 period: float):
        super().__init__()
        self._meshcat = meshcat
        self._position = np.asarray(position, float)
        self._n_classes = n_classes
        self._shown = {}
        self.DeclareVectorInputPort("segment_state", 1)
        self.DeclareVectorInputPort("recall", 4)
        self.DeclareInitializationPublishEvent(self._create)
        self.DeclarePeriodicPublishEvent(period, 0.0, self._publish)

    def _paths(self):
        return ([f"{PREFIX}/segment/idle", f"{PREFIX}/segment/active",
                 f"{PREFIX}/recalled/failed"]
                + [f"{PREFIX}/recalled/class_{c}"
                   for c in range(self._n_classes)])

    def _create(self, context):
        m, p = self._meshcat, self._position
        for name, rgba in (("idle", Rgba(0.6, 0.6, 0.6, 1)),
                           ("active", Rgba(0.1, 0.8, 0.2, 1))):
            m.SetObject(f"{PREFIX}/segment/{name}", Sphere(0.03), rgba)
            m.SetTransform(f"{PREFIX}/segment/{name}", RigidTransform(p))
        cube = RigidTransform(p + [0, 0, 0.08])
        m.SetObject(f"{PREFIX}/recalled/failed", Box(0.05, 0.05, 0.05),
                    Rgba(0, 0, 0, 1))
        m.SetTransform(f"{PREFIX}/recalled/failed", cube)
        for c in range(self._n_classes):
            path = f"{PREFIX}/recalled/class_{c}"
            m.SetObject(path, Box(0.05, 0.05, 0.05), class_colour(c))
            m.SetTransform(path, cube)
        self._shown = {}
        self._show(context.get_time(), {f"{PREFIX}/segment/idle"})

    def _show(self, t, visible: set):
        recording = self._meshcat.get_mutable_recording()
        for path in self._paths():
            value = path in visible
            if self._shown.get(path) != value:
                self._meshcat.SetProperty(path, "visible", value)
                recording.SetProperty(recording.frame(t), path, "visible",
                                      value)
                self._shown[path] = value

    def _publish(self, context):
        active = self.get_input_port(0).Eval(context)[0] > 0
        visible = {f"{PREFIX}/segment/{'active' if active else 'idle'}"}
        if self.get_input_port(1).HasValue(context):
            count, c, _, failed = self.get_input_port(1).Eval(context)
            if count > 0:
                visible.add(f"{PREFIX}/recalled/failed" if failed or c < 0
                            else f"{PREFIX}/recalled/class_{int(c)}")
        self._show(context.get_time(), visible)
