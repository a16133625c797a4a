"""F5, the ventral premotor area: motor classes learned by TGAR-HMM.

F5 keeps the last few seconds of the observer's sensed arm joint angles.
When STSp reports a completed primitive (its ``last_segment``), F5 takes
that primitive's frames, finds its motor class (or founds one) and learns
it (``MotorClasses``: TGARM structure, Baum-Welch parameters, Eqs 14-22).
The learned repertoire lives in the context (abstract state).

Ports
-----
inputs ``q_sensed`` (20, ROBOTIS order), ``segment`` ([primitives
completed, first frame, last frame], from STSp) and, optionally,
``recalled_class`` ([recalls so far, motor class to imitate (-1 none),
...]: a pathway's ``recall_v0``) or ``motor_sequence`` ([behaviours so far,
length, motor classes]: the behaviour level's, a behaviour to imitate as
one movement, its primitives one after another); ``segment`` is optional
too (unconnected in the recall phase); outputs
``active_node`` (the most likely node of the current pose, numbered
across classes; -1 before any), ``node_count``, ``motor_class`` (of the
last primitive learned or classified; -1 before any), ``motor_segment``
([primitives completed, first frame, last frame, motor class] of the latest
one: what the pathways associate with), ``class_count``,
``executed_class`` (the class whose primitive it is playing, -1 while it
holds a pose: what the observer imitates) and ``desired_state`` ([q; v],
40, ROBOTIS order: when a class is recalled, its primitive generated along
the most likely state path (``TGARHMM.generate``) over the class's mean
duration, from the pose held when it was recalled; otherwise that pose,
still).

With ``learning=False`` (the phases after babbling) F5 classifies each
primitive (``MotorClasses.classify``, -1 when no class resonates) and learns
nothing.

F5 knows the body only through its ``JointLayout`` (given by
``build.py``): how many joints ``q_sensed`` has, which are the arms', and
each joint's limits. A frame with a NaN or a joint beyond its own limits
(by more than ``LIMIT_MARGIN_RAD``) is skipped and counted
(``F5State.rejected_frames``), never learned.
"""

from __future__ import annotations

import copy
import dataclasses

import numpy as np
from pydrake.common.value import Value
from pydrake.systems.framework import LeafSystem

from mns_drake.areas.events import (
    MotorSegment,
    MotorSequence,
    Recall,
    Segment,
    pack,
    read,
    size,
)
from mns_drake.learning.gaussians import gaussian_log_likelihoods
from mns_drake.learning.motor_classes import MotorClasses
from mns_drake.plugins.registry import check_motor_model
from mns_drake.scenario.areas import FixedHmm, Plugin

# A PD-tracked joint may overshoot its limit by a little under the plant's
# limit constraint: that is not a fault.
LIMIT_MARGIN_RAD = 0.05


@dataclasses.dataclass(frozen=True)
class JointLayout:
    """The body as F5 sees it: ``n_joints`` sensed joints, the rows
    ``arm`` of them that primitives move (and F5 learns and plays), and
    every joint's ``lower`` and ``upper`` limits (rad)."""
    n_joints: int
    arm: np.ndarray
    lower: np.ndarray
    upper: np.ndarray

    def valid(self, q) -> bool:
        """Finite and within every joint's limits (and the margin)."""
        return bool(np.all(np.isfinite(q))
                    and np.all(q >= self.lower - LIMIT_MARGIN_RAD)
                    and np.all(q <= self.upper + LIMIT_MARGIN_RAD))


@dataclasses.dataclass
class F5State:
    """What F5 has learned and what it still needs to see.

    ``recent`` is a ring of the last frames' arm joint angles (row =
    frame % its length). Copies share the repertoire until one of them
    learns (copy on write): the framework copies the state at every frame,
    the repertoire changes once a primitive.
    """
    repertoire: MotorClasses
    recent: np.ndarray                 # frames x arm joints
    recent_frames: np.ndarray          # the frame number of each row
    segments_seen: int = 0
    rejected_frames: int = 0
    last_class: int = -1
    active_node: int = -1
    # Each learned segment: (first frame, last frame, class).
    learned: list = dataclasses.field(default_factory=list)
    # Imitation: the pose held (ROBOTIS order), the first frame of the
    # playback, its arm trajectory and the class of each of its frames.
    hold: np.ndarray | None = None
    playback_start: int = -1
    playback: np.ndarray | None = None
    playback_classes: np.ndarray | None = None
    recalls_seen: int = 0
    sequences_seen: int = 0
    # Each primitive played: (recalls seen, first frame, frames, class);
    # each behaviour: (behaviours seen, first frame, frames, classes).
    played: list = dataclasses.field(default_factory=list)
    played_sequences: list = dataclasses.field(default_factory=list)
    # Every node of every class stacked (means, inverse Cholesky factors,
    # 1/2 log-determinants), for the active node; derived from the
    # repertoire, rebuilt after it learns, shared by copies as it is.
    stacked: tuple | None = None

    def __deepcopy__(self, memo):
        return dataclasses.replace(self, recent=self.recent.copy(),
                                   recent_frames=self.recent_frames.copy(),
                                   learned=list(self.learned),
                                   played=list(self.played),
                                   played_sequences=list(
                                       self.played_sequences),
                                   hold=self.hold.copy())

    def learn(self, O) -> int:
        self.repertoire = copy.deepcopy(self.repertoire)
        self.stacked = None
        return self.repertoire.learn_segment(O)

    def stacked_nodes(self) -> tuple:
        if self.stacked is None:
            maps = [m.gaussians for m in self.repertoire.classes_]
            self.stacked = (
                np.concatenate([m.means_ for m in maps]),
                np.concatenate([m.cholesky_inv() for m in maps]),
                np.concatenate([m.half_logdet() for m in maps]))
        return self.stacked


def make_repertoire(config, *, n_joints: int | None = None
                    ) -> MotorClasses:
    """F5's estimator from an ``F5`` scenario record. A plugin motor model
    is held to its contract (``plugins.MotorModel``) on segments of
    ``n_joints`` arm joints first, when given."""
    common = dict(vigilance=config.vigilance,
                  initial_covariance=config.initial_covariance,
                  covariance_floor=config.covariance_floor,
                  class_match=config.class_match)
    m = config.model
    if isinstance(m, Plugin):
        repertoire = MotorClasses(model="plugin", plugin=m.name,
                                  plugin_settings=m.settings, **common)
        if n_joints is not None:
            check_motor_model(m.name, repertoire._new_model(), n_joints)
        return repertoire
    if isinstance(m, FixedHmm):
        return MotorClasses(model="fixed_hmm", n_states=m.n_states,
                            n_iter=m.n_iter, tol=m.tol, **common)
    return MotorClasses(model="tgar_hmm", pi0=m.pi0, a0=m.a0, **common)


class F5(LeafSystem):
    """F5 (see the module docstring)."""

    def __init__(self, config, *, joints: JointLayout, period: float,
                 memory_s: float = 10.0, learning: bool = True,
                 repertoire: MotorClasses | None = None,
                 hold: np.ndarray | None = None):
        """``joints``: the body's layout and limits. ``repertoire``: learned
        motor classes to start from (a later phase's); default none.
        ``hold``: the pose to hold until a recall (default: the sensed
        pose, frame by frame)."""
        super().__init__()
        self._config = copy.deepcopy(config)
        self._joints = joints
        n, arm = joints.n_joints, joints.arm
        self.learning = learning
        # Without a pose to hold, hold the sensed one until a recall.
        self._track_pose = hold is None
        self._period = period
        self._memory = int(round(memory_s / period))
        self.DeclareVectorInputPort("q_sensed", n)
        self.DeclareVectorInputPort("segment", size(Segment))
        # Optional (the recall phase): the motor class to imitate, -1 none;
        # or a behaviour, its classes one after another.
        self.DeclareVectorInputPort("recalled_class", size(Recall))
        self._sequence = self.DeclareVectorInputPort("motor_sequence",
                                                     size(MotorSequence))
        self._state_index = self.DeclareAbstractState(Value(F5State(
            repertoire if repertoire is not None
            else make_repertoire(self._config, n_joints=len(arm)),
            np.zeros((self._memory, len(arm))),
            np.full(self._memory, -1),
            hold=np.zeros(n) if hold is None else np.array(hold, float))))
        self.DeclarePeriodicUnrestrictedUpdateEvent(period, 0.0, self._update)
        ticket = {self.abstract_state_ticket(self._state_index)}
        for name, value in (
                ("active_node", lambda s: s.active_node),
                ("node_count", lambda s: s.repertoire.n_nodes_),
                ("motor_class", lambda s: s.last_class),
                ("class_count", lambda s: len(s.repertoire.classes_))):
            self.DeclareVectorOutputPort(
                name, 1, lambda c, o, value=value: o.SetAtIndex(
                    0, value(self.state(c))), prerequisites_of_calc=ticket)
        self.DeclareVectorOutputPort(
            "motor_segment", size(MotorSegment),
            lambda c, o: o.SetFromVector(
                self._motor_segment(self.state(c))),
            prerequisites_of_calc=ticket)
        self.DeclareVectorOutputPort(
            "executed_class", 1, self._calc_executed_class,
            prerequisites_of_calc=ticket | {self.time_ticket()})
        self.DeclareVectorOutputPort(
            "desired_state", 2 * n, self._calc_desired_state,
            prerequisites_of_calc=ticket | {self.time_ticket()})

    def state(self, context) -> F5State:
        """The learned state in ``context`` (read only)."""
        return context.get_abstract_state(self._state_index).get_value()

    @staticmethod
    def _motor_segment(s: F5State):
        if not s.learned:
            return pack(MotorSegment, count=0, first=-1, last=-1,
                        motor_class=-1)
        first, last, c = s.learned[-1]
        return pack(MotorSegment, count=len(s.learned), first=first,
                    last=last, motor_class=c)

    def _update(self, context, state):
        s = state.get_mutable_abstract_state(self._state_index) \
            .get_mutable_value()
        frame = int(round(context.get_time() / self._period))
        q_all = self.get_input_port(0).Eval(context)
        q = q_all[self._joints.arm]
        if self._joints.valid(q_all):
            s.recent[frame % self._memory] = q
            s.recent_frames[frame % self._memory] = frame
        else:
            # Never learned: the frame stays missing from the ring.
            s.rejected_frames += 1
            s.recent_frames[frame % self._memory] = -1
            q = None
        segment = read(Segment, self.get_input_port(1), context)
        if segment is not None and int(segment.count) > s.segments_seen:
            s.segments_seen = int(segment.count)
            first, last = segment.first, segment.last
            rows = np.flatnonzero((s.recent_frames >= first)
                                  & (s.recent_frames <= last))
            rows = rows[np.argsort(s.recent_frames[rows])]
            if len(rows) >= 2:
                O = s.recent[rows]
                s.last_class = s.learn(O) if self.learning else \
                    s.repertoire.classify(O)[0]
                s.learned.append((int(first), int(last), s.last_class))
        if q is not None and s.repertoire.classes_:
            s.active_node = self._active_node(s, q)
        if self._track_pose and s.playback is None and q is not None:
            s.hold = np.array(q_all)
        recalled = read(Recall, self.get_input_port(2), context)
        if recalled is not None and int(recalled.count) > s.recalls_seen:
            s.recalls_seen = int(recalled.count)
            self._start_playback(s, int(recalled.response), frame)
        sequence = read(MotorSequence, self._sequence, context)
        if sequence is not None and int(sequence.count) > s.sequences_seen:
            s.sequences_seen = int(sequence.count)
            self._play_sequence(s, [int(getattr(sequence, f"class_{i}"))
                                    for i in range(int(sequence.length))],
                                frame)

    def _generated(self, s, c) -> np.ndarray:
        """Class ``c``'s primitive generated over its mean training
        duration (frames x arm joints)."""
        model = s.repertoire.classes_[c]
        n = max(2, int(round(model.n_samples_seen_ / model.n_sequences_)))
        return model.generate(n)

    def _start_playback(self, s, c, frame):
        """A newly recalled class starts its generated primitive at the
        next frame; the arms are held where the previous command left
        them."""
        if not 0 <= c < len(s.repertoire.classes_):
            return
        self._begin(s, frame, [self._generated(s, c)], [c])
        s.played.append((s.recalls_seen, frame + 1, len(s.playback), c))

    def _play_sequence(self, s, classes, frame):
        """A behaviour named: its classes' primitives one after another,
        as one movement (a class not known is left out), from the next
        frame or, while a playback is under way, after it."""
        known = [c for c in classes if 0 <= c < len(s.repertoire.classes_)]
        if not known:
            return
        parts = [self._generated(s, c) for c in known]
        start = frame + 1
        if s.playback is not None and frame < s.playback_start + len(
                s.playback):
            start = s.playback_start + len(s.playback)
            s.playback_classes = np.concatenate(
                [s.playback_classes, _frame_classes(parts, known)])
            s.playback = np.concatenate([s.playback, *parts])
        else:
            self._begin(s, frame, parts, known)
        s.played_sequences.append((s.sequences_seen, start,
                                   sum(len(p) for p in parts), tuple(known)))

    def _begin(self, s, frame, parts, classes):
        # A new playback from the next frame, the arms held where the
        # previous command left them.
        arm = self._joints.arm
        s.hold[arm] = self._commanded(s, frame)[0][arm]
        s.playback = np.concatenate(parts)
        s.playback_classes = _frame_classes(parts, classes)
        s.playback_start = frame + 1

    def _calc_executed_class(self, context, output):
        s = self.state(context)
        k = int(round(context.get_time() / self._period)) - s.playback_start
        playing = s.playback is not None and 0 <= k < len(s.playback)
        output.SetAtIndex(0, s.playback_classes[k] if playing else -1)

    def _calc_desired_state(self, context, output):
        q, v = self._commanded(self.state(context),
                               int(round(context.get_time() / self._period)))
        output.SetFromVector(np.concatenate([q, v]))

    def _commanded(self, s, frame):
        q, v = s.hold.copy(), np.zeros(self._joints.n_joints)
        if s.playback is not None:
            arm, k = self._joints.arm, frame - s.playback_start
            if k >= 0:
                T = len(s.playback)
                q[arm] = s.playback[min(k, T - 1)]
                if k < T - 1:
                    v[arm] = (s.playback[k + 1] - s.playback[k]) / \
                        self._period
        return q, v

    @staticmethod
    def _active_node(s: F5State, q) -> int:
        """The node of highest log-likelihood (Eq 14) over every class, as
        numbered class after class."""
        return int(np.argmax(gaussian_log_likelihoods(
            np.asarray(q, float)[None], *s.stacked_nodes())[0]))


def _frame_classes(parts, classes) -> np.ndarray:
    """The class of each frame of the primitives ``parts`` played one
    after another (part i of class ``classes[i]``)."""
    return np.concatenate([np.full(len(p), c)
                           for p, c in zip(parts, classes)])
