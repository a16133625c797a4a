"""Babbling schedules over a repertoire, and the joint-based truth.

A primitive is a start and an end pose in joint space joined by a
minimum-jerk profile (the repertoire's, ``robot/repertoire.py``; Table 1's
by default: twelve raise from rest, arms hanging, and twelve lower back).
A babbling schedule is a walk over the repertoire's poses, for Table 1 a
random sequence of raise-lower pairs (docs/design.md, "Metrics"). The
ground-truth start and end of every primitive are recovered from the
*sensed* joint angles by one joint-speed threshold, the paper's
joint-based segmentation. Pure numpy: no pydrake here.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from mns_drake.intervals import most_overlapping
from mns_drake.robot.darwin_op import HEAD_TILT_DEFAULT, rest_pose
from mns_drake.robot.repertoire import REST, Action, Repertoire, table1

# The built-in repertoire, the paper's Table 1 (repertoires/table1.yaml).
TABLE1 = table1()
# Table 1's order.
LABELS = TABLE1.labels
RAISE_LABELS = tuple(label for label in LABELS
                     if TABLE1.primitives[label].start == REST)
# Each raise's lower: the one primitive back from the pose it reaches.
LOWER_OF = {label: TABLE1.exits(TABLE1.primitives[label].end)[0]
            for label in RAISE_LABELS}
RAISE_OF = {lower: raise_ for raise_, lower in LOWER_OF.items()}


def make_action(label: str, head_tilt: float = HEAD_TILT_DEFAULT,
                repertoire: Repertoire = TABLE1) -> Action:
    """The primitive named ``label`` of ``repertoire`` (Table 1's)."""
    return repertoire.action(label, head_tilt)


def min_jerk(s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Minimum-jerk phase and its derivative d/ds for s in [0, 1]."""
    s = np.clip(s, 0.0, 1.0)
    return (10 * s**3 - 15 * s**4 + 6 * s**5,
            30 * s**2 - 60 * s**3 + 30 * s**4)


@dataclasses.dataclass(frozen=True)
class ScheduledPrimitive:
    """One primitive of a schedule: commanded from t0 for ``duration`` s."""
    label: str
    t0: float
    duration: float

    @property
    def t1(self) -> float:
        return self.t0 + self.duration


@dataclasses.dataclass(frozen=True)
class ScheduledChain:
    """Primitives ``first`` .. ``first + length - 1`` of a schedule,
    performed without pauses: the behaviour ``behaviour``, or a chain that
    is none (None); ``watched``: shown, and named, to be learned."""
    behaviour: str | None
    first: int
    length: int
    watched: bool = False


@dataclasses.dataclass(frozen=True)
class Schedule:
    """A schedule: primitives in time order, then a final hold; in a
    recall of behaviours, the chains they make."""
    primitives: tuple[ScheduledPrimitive, ...]
    end_time: float
    head_tilt: float = HEAD_TILT_DEFAULT
    repertoire: Repertoire = TABLE1
    chains: tuple[ScheduledChain, ...] = ()

    def chain_span(self, chain: ScheduledChain) -> tuple[float, float]:
        """When ``chain`` is performed: its first primitive's start and
        its last's end (s)."""
        return (self.primitives[chain.first].t0,
                self.primitives[chain.first + chain.length - 1].t1)

    def __post_init__(self):
        starts = np.array([p.t0 for p in self.primitives])
        object.__setattr__(self, "_starts", starts)
        object.__setattr__(self, "_actions", {
            p.label: self.repertoire.action(p.label, self.head_tilt)
            for p in self.primitives})

    def action(self, label: str) -> Action:
        return self._actions[label]

    def desired_state(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        """Commanded joint positions and velocities at time t."""
        i = int(np.searchsorted(self._starts, t, side="right")) - 1
        if i < 0:
            first = self.primitives[0] if self.primitives else None
            q = (self.action(first.label).q_start if first
                 else rest_pose(self.head_tilt))
            return q.copy(), np.zeros_like(q)
        p = self.primitives[i]
        a = self.action(p.label)
        s = (t - p.t0) / p.duration
        phase, dphase = min_jerk(np.asarray(s))
        if s >= 1.0:
            dphase = 0.0
        dq = a.q_end - a.q_start
        return a.q_start + phase * dq, dphase / p.duration * dq


def make_schedule(*, labels, repetitions: int, duration_range_s,
                  pause_range_s, fluid_probability: float,
                  rng: np.random.Generator, lead_in_s: float = 0.5,
                  head_tilt: float = HEAD_TILT_DEFAULT,
                  repertoire: Repertoire = TABLE1) -> Schedule:
    """A random babbling schedule: a walk over ``repertoire``'s poses.

    The walk (``Repertoire.walk``) makes excursions from rest, each
    primitive among ``labels`` that leaves rest ``repetitions`` times in a
    random order (for Table 1: each raise, then its lower; a lower in
    ``labels`` brings its raise in). Every primitive's duration is drawn
    from its own duration range or else ``duration_range_s``; between two
    primitives there is a pause drawn from ``pause_range_s``, or, with
    probability ``fluid_probability``, none (a fluid transition). All
    randomness comes from ``rng``.
    """
    t = lead_in_s
    primitives = []
    for label in repertoire.walk(labels, repetitions, rng):
        duration = float(rng.uniform(
            *(repertoire.primitives[label].duration_range_s
              or duration_range_s)))
        primitives.append(ScheduledPrimitive(label, t, duration))
        t += duration
        if rng.uniform() >= fluid_probability:
            t += float(rng.uniform(*pause_range_s))
    return Schedule(tuple(primitives), end_time=t + lead_in_s,
                    head_tilt=head_tilt, repertoire=repertoire)


def make_behaviour_schedule(*, names, watched: int, repetitions: int,
                            unknown_chains: int, duration_range_s,
                            pause_range_s, rng: np.random.Generator,
                            known=None, lead_in_s: float = 0.5,
                            head_tilt: float = HEAD_TILT_DEFAULT,
                            repertoire: Repertoire = TABLE1) -> Schedule:
    """A partner's performance of behaviours: each of ``names`` shown
    ``watched`` times in turn (to be learned), then each ``repetitions``
    times and ``unknown_chains`` chains that are no behaviour (one to
    three random excursions from rest, ``Repertoire.random_chain``, each
    leaving rest by a primitive among ``known`` if given), all in a
    random order. A chain's primitives follow each other without a
    pause; chains are apart by a pause drawn from ``pause_range_s``."""
    order = [(name, True) for _ in range(watched) for name in names]
    tests = [(name, False) for name in names for _ in range(repetitions)]
    tests += [(None, False)] * unknown_chains
    rng.shuffle(tests)
    t, primitives, chains = lead_in_s, [], []
    for name, shown in order + tests:
        labels = repertoire.behaviours[name].primitives if name else \
            _unknown_chain(repertoire, rng, known)
        chains.append(ScheduledChain(name, len(primitives), len(labels),
                                     shown))
        for label in labels:
            duration = float(rng.uniform(
                *(repertoire.primitives[label].duration_range_s
                  or duration_range_s)))
            primitives.append(ScheduledPrimitive(label, t, duration))
            t += duration
        t += float(rng.uniform(*pause_range_s))
    return Schedule(tuple(primitives), end_time=t + lead_in_s,
                    head_tilt=head_tilt, repertoire=repertoire,
                    chains=tuple(chains))


def _unknown_chain(repertoire: Repertoire, rng, known,
                   tries: int = 1000) -> tuple:
    # Drawn again until it is no behaviour's chain.
    for _ in range(tries):
        chain = repertoire.random_chain(rng, int(rng.integers(1, 4)), known)
        if repertoire.behaviour_of(chain) is None:
            return chain
    raise ValueError("recall.behaviours.unknown_chains: every chain of one "
                     "to three excursions drawn is a behaviour's")


@dataclasses.dataclass(frozen=True)
class Segment:
    """A primitive found in a joint stream: frames [start, end], inclusive."""
    label: str
    start: int
    end: int


def joint_segments(times: np.ndarray, q: np.ndarray, schedule: Schedule, *,
                   speed_threshold: float, min_frames: int = 3
                   ) -> list[Segment]:
    """The joint-based segmentation: frames where a joint moves.

    A frame is active when the largest speed of the joints the schedule's
    repertoire moves (``Repertoire.moved_joints``), by central
    differences of ``q`` (frames x 20, ROBOTIS order) at the sample
    ``times``, exceeds ``speed_threshold`` (rad/s). Runs of active frames
    shorter than ``min_frames`` are dropped; each run is labelled by the
    scheduled primitive it overlaps most.
    """
    moved = schedule.repertoire.moved_joints()
    speed = np.abs(np.gradient(q[:, moved], times, axis=0)).max(axis=1)
    active = speed > speed_threshold
    edges = np.flatnonzero(np.diff(np.r_[0, active.astype(int), 0]))
    segments = []
    for start, stop in zip(edges[::2], edges[1::2]):
        if stop - start < min_frames:
            continue
        p = most_overlapping((times[start], times[stop - 1]),
                             schedule.primitives, lambda p: (p.t0, p.t1))
        if p is not None:
            segments.append(Segment(p.label, int(start), int(stop - 1)))
    return segments
