"""What a phase's diagram is built from and hands back.

``BuildMnsDiagram`` (``diagram/build.py``) takes what is ``Learned`` so
far and, for a part of a phase, a ``Shard`` (``distributed/shards.py``) or,
for the association's pathways alone, a ``Replay``
(``pipeline/association.py``); it returns an ``MnsDiagram``: the diagram
and the handles a run reads it by (the areas, the loggers).
"""

from __future__ import annotations

import dataclasses

import numpy as np
from pydrake.geometry import MeshcatVisualizer
from pydrake.systems.framework import Diagram
from pydrake.systems.primitives import VectorLogSink

from mns_drake.areas.aip import AIP
from mns_drake.areas.behaviours import Behaviours
from mns_drake.areas.f5 import F5, make_repertoire
from mns_drake.areas.pf import PF
from mns_drake.areas.stsa import STSa
from mns_drake.areas.stsp import make_channel, make_varied_channel
from mns_drake.learning.motor_classes import MotorClasses
from mns_drake.learning.tgar_am import TGARAM
from mns_drake.robot.actions import Schedule
from mns_drake.robot.scene import Scene
from mns_drake.scenario import Scenario
from mns_drake.seeds import stream


@dataclasses.dataclass
class Learned:
    """Everything the brain has learned, handed from phase to phase (and
    saved in model.npz)."""
    # View -> its STSp channel.
    stsp: dict
    f5: MotorClasses
    pf: TGARAM | None = None
    stsa: TGARAM | None = None
    # STSa: motor class -> view-invariant unit.
    stsa_units: dict = dataclasses.field(default_factory=dict)
    aip: TGARAM | None = None


def varied_views(scenario: Scenario, phase: str = "babbling") -> list:
    """The views with a moving camera in ``phase`` (viewpoint variety):
    every trained perspective camera, if the variety is active then."""
    if not scenario.viewpoint_variety.active(phase):
        return []
    return [p.name for p in scenario.perspectives
            if p.trained and p.kind == "camera"]


def varied_channel(scenario: Scenario, view: str):
    """A new STSp channel of ``view``, which has a moving camera while
    babbling (``make_varied_channel``; its part detector, if any, seeded
    from the scenario's seed and the view's place among the
    perspectives)."""
    k = [p.name for p in scenario.perspectives].index(view)
    seed = np.random.SeedSequence(stream(
        scenario.random_seed, "body_part_detector", k)).generate_state(1)
    return make_varied_channel(scenario.stsp, scenario.viewpoint_variety,
                               seed=int(seed[0]))


def untrained(scenario: Scenario) -> Learned:
    """What a later phase's diagram can be built from before anything is
    learned (a diagram's structure does not depend on what is learned):
    a new STSp channel per trained view (with view-tolerant features
    where babbling gives it a moving camera) and an empty F5."""
    varied = varied_views(scenario)
    return Learned(stsp={
        v: varied_channel(scenario, v) if v in varied
        else make_channel(scenario.stsp)
        for v in scenario.view_names(trained_only=True)},
        f5=make_repertoire(scenario.f5))


@dataclasses.dataclass(frozen=True)
class Shard:
    """The part of a phase one worker simulates (``distributed/shards.py``):
    these perspectives and (recall) noisy streams of the self view, and
    the self view with its STSp and F5 if ``self_view`` (always in recall:
    F5's imitation moves the observer, whom other cameras may see). An
    association shard has the frozen areas only (see ``Replay``)."""
    views: tuple = ()
    noise: tuple = ()
    self_view: bool = True


@dataclasses.dataclass(frozen=True)
class Replay:
    """The association phase's frozen senses as its shards logged them:
    what the pathways read (``pathway_inputs``), which a diagram of the
    pathways alone learns from (``mns_drake/pipeline/association.py``)."""
    # The cameras, in the whole diagram's order.
    views: tuple
    # "stsp_<name>.<port>" and "f5.motor_segment" -> (times, values).
    signals: dict
    # The STSp streams the signals are of (views and moving cameras).
    streams: tuple = ()


@dataclasses.dataclass
class LoggedSignal:
    """Where a logged signal's samples are: its logger, and its rows in
    that logger's data."""
    logger: VectorLogSink
    rows: slice


@dataclasses.dataclass
class MnsDiagram:
    """A built diagram and the handles a run needs."""
    diagram: Diagram
    # None in an association replay (the pathways alone).
    scene: Scene | None
    schedule: Schedule
    phase: str
    # Signal name -> LoggedSignal (sampled at the camera rate, the
    # foreground share at its own).
    loggers: dict
    visualizer: MeshcatVisualizer | None
    # View (or noisy stream) name -> its STSp channel (a replay's: the
    # playback of what it output).
    stsp: dict
    f5: F5 | None
    pf: PF | None = None
    stsa: STSa | None = None
    aip: AIP | None = None
    # The cameras whose foreground share is logged, in its columns' order.
    share_columns: tuple = ()
    # Recall: view -> routing.Route of each perspective.
    routes: dict = dataclasses.field(default_factory=dict)
    # The brain sub-diagram: the areas and their pathways.
    brain: Diagram | None = None
    # A recall of behaviours: the behaviour level.
    behaviours: Behaviours | None = None

    def learned(self, root_context) -> Learned:
        """What the diagram's areas hold in ``root_context``."""
        return Learned(
            stsp=self.channels(root_context, [
                v for v in self.stsp if v in self.scene.cameras]),
            f5=self.f5.state(self.f5.GetMyContextFromRoot(root_context))
            .repertoire,
            **self.memories(root_context))

    def channels(self, root_context, views=None) -> dict:
        """View -> its STSp channel in ``root_context`` (``views``: all by
        default), the view-tolerant features' last, partial block learned
        (``SlowFeatureSegmenter.end_of_phase``) on one BLAS thread as in
        the simulation: a shard's model and the whole diagram's are then
        equal to the last bit."""
        from mns_drake.blas import single_threaded_blas
        with single_threaded_blas():
            return {v: self.stsp[v].channel(
                        self.stsp[v].GetMyContextFromRoot(root_context))
                    .end_of_phase()
                    for v in (self.stsp if views is None else views)}

    def memories(self, root_context) -> dict:
        """What the pathways hold in ``root_context``: ``Learned``'s pf,
        stsa, stsa_units and aip (None where the diagram has no such
        area)."""
        memories = {"pf": None, "stsa": None, "stsa_units": {}, "aip": None}
        if self.pf is not None:
            memories["pf"] = self.pf.state(
                self.pf.GetMyContextFromRoot(root_context)).memory
        if self.stsa is not None:
            state = self.stsa.state(
                self.stsa.GetMyContextFromRoot(root_context))
            memories["stsa"] = state.memory
            memories["stsa_units"] = state.responses
        if self.aip is not None:
            memories["aip"] = self.aip.memory(
                self.aip.GetMyContextFromRoot(root_context))
        return memories

    def log(self, root_context, name: str):
        """(times, values frames x n) of logged signal ``name``."""
        signal = self.loggers[name]
        log = signal.logger.FindLog(root_context)
        return log.sample_times().copy(), log.data()[signal.rows].T.copy()

    def logs(self, root_context) -> dict:
        """Signal name -> ``log`` of every logged signal."""
        return {name: self.log(root_context, name) for name in self.loggers}
