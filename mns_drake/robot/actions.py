"""The 24 arm primitives of Table 1, babbling schedules and joint-based truth.

A primitive is a start and an end pose in joint space joined by a
minimum-jerk profile. Twelve raise from rest (arms hanging) and twelve lower
back, so a babbling schedule is a random sequence of raise-lower pairs
(docs/design.md, "Metrics"). The ground-truth start and end of every primitive
are recovered from the *sensed* joint angles by one joint-speed threshold,
the paper's joint-based segmentation. Pure numpy: no pydrake here.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from mns_drake.intervals import most_overlapping
from mns_drake.robot.darwin_op import (
    ARM_INDICES,
    ARM_POSES_R,
    HEAD_TILT_DEFAULT,
    rest_pose,
    set_arm,
)

# label -> (description, arms, pose). "front" without a number in the
# paper's labels is through the front to overhead (180 deg).
_RAISES = {
    "RAR180": ("Right Arm Raise 180deg", "r", "side180"),
    "LAR180": ("Left Arm Raise 180deg", "l", "side180"),
    "BAR180": ("Both Arms Raise 180deg", "rl", "side180"),
    "RAR90": ("Right Arm Raise 90deg", "r", "sideways90"),
    "LAR90": ("Left Arm Raise 90deg", "l", "sideways90"),
    "BAR90": ("Both Arms Raise 90deg", "rl", "sideways90"),
    "RRAF": ("Raise Right Arm Front", "r", "front180"),
    "RLAF": ("Raise Left Arm Front", "l", "front180"),
    "RBAF": ("Raise Both Arm Front", "rl", "front180"),
    "RRAF90": ("Raise Right Arm Front 90deg", "r", "forward90"),
    "RLAF90": ("Raise Left Arm Front 90deg", "l", "forward90"),
    "RBAF90": ("Raise Both Arms Front 90deg", "rl", "forward90"),
}
# Each raise's lower, by the paper's labels.
LOWER_OF = {
    "RAR180": "RAL180", "LAR180": "LAL180", "BAR180": "BAL180",
    "RAR90": "RAL90", "LAR90": "LAL90", "BAR90": "BAL90",
    "RRAF": "LRAF", "RLAF": "LLAF", "RBAF": "LBAF",
    "RRAF90": "LRAF90", "RLAF90": "LLAF90", "RBAF90": "LBAF90",
}
RAISE_OF = {lower: raise_ for raise_, lower in LOWER_OF.items()}
LOWER_DESCRIPTIONS = {
    "RAL180": "Right Arm Lower 180deg", "LAL180": "Left Arm Lower 180deg",
    "BAL180": "Both Arms Lower 180deg", "RAL90": "Right Arm Lower 90deg",
    "LAL90": "Left Arm Lower 90deg", "BAL90": "Both Arms Lower 90deg",
    "LRAF": "Lower Right Arm Front", "LLAF": "Lower Left Arm Front",
    "LBAF": "Lower Both Arms Front", "LRAF90": "Lower Right Arm Front 90deg",
    "LLAF90": "Lower Left Arm Front 90deg",
    "LBAF90": "Lower Both Arms Front 90deg",
}

# Table 1's order.
LABELS = ("RAR180", "RBAF", "RAL180", "LBAF", "LAR180", "RLAF90", "LAL180",
          "LLAF90", "BAR180", "RRAF", "BAL180", "LRAF", "LAR90", "RRAF90",
          "LAL90", "LRAF90", "RAR90", "RLAF", "RAL90", "LLAF", "BAR90",
          "RBAF90", "BAL90", "LBAF90")
RAISE_LABELS = tuple(label for label in LABELS if label in _RAISES)


@dataclasses.dataclass(frozen=True)
class Action:
    """One Table 1 primitive: a start and an end pose (ROBOTIS order)."""
    label: str
    description: str
    q_start: np.ndarray
    q_end: np.ndarray


def make_action(label: str, head_tilt: float = HEAD_TILT_DEFAULT) -> Action:
    """The primitive named ``label`` (a Table 1 label)."""
    if label not in LABELS:
        raise ValueError(f"unknown action label {label!r}; allowed: "
                         f"{', '.join(LABELS)}")
    raise_label = RAISE_OF.get(label, label)
    description, arms, pose = _RAISES[raise_label]
    rest = rest_pose(head_tilt)
    raised = rest.copy()
    for side in arms:
        set_arm(raised, side, ARM_POSES_R[pose])
    if label == raise_label:
        return Action(label, description, rest, raised)
    return Action(label, LOWER_DESCRIPTIONS[label], raised, rest)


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
class Schedule:
    """A babbling schedule: primitives in time order, then a final hold."""
    primitives: tuple[ScheduledPrimitive, ...]
    end_time: float
    head_tilt: float = HEAD_TILT_DEFAULT

    def __post_init__(self):
        starts = np.array([p.t0 for p in self.primitives])
        object.__setattr__(self, "_starts", starts)
        object.__setattr__(self, "_actions", {
            p.label: make_action(p.label, self.head_tilt)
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
                  head_tilt: float = HEAD_TILT_DEFAULT) -> Schedule:
    """A random babbling schedule of raise-lower pairs.

    Each raise among ``labels`` (a lower in ``labels`` brings its raise in)
    occurs ``repetitions`` times in a random order, each followed by its
    lower. Every primitive's duration is drawn from ``duration_range_s``;
    between two primitives there is a pause drawn from ``pause_range_s``,
    or, with probability ``fluid_probability``, none (a fluid transition).
    All randomness comes from ``rng``.
    """
    raises = sorted({RAISE_OF.get(label, label) for label in labels},
                    key=RAISE_LABELS.index)
    order = [r for r in raises for _ in range(repetitions)]
    rng.shuffle(order)
    t = lead_in_s
    primitives = []
    for raise_label in order:
        for label in (raise_label, LOWER_OF[raise_label]):
            duration = float(rng.uniform(*duration_range_s))
            primitives.append(ScheduledPrimitive(label, t, duration))
            t += duration
            if rng.uniform() >= fluid_probability:
                t += float(rng.uniform(*pause_range_s))
    return Schedule(tuple(primitives), end_time=t + lead_in_s,
                    head_tilt=head_tilt)


@dataclasses.dataclass(frozen=True)
class Segment:
    """A primitive found in a joint stream: frames [start, end], inclusive."""
    label: str
    start: int
    end: int


def joint_segments(times: np.ndarray, q: np.ndarray, schedule: Schedule, *,
                   speed_threshold: float, min_frames: int = 3
                   ) -> list[Segment]:
    """The joint-based segmentation: frames where an arm joint moves.

    A frame is active when the largest arm-joint speed, by central
    differences of ``q`` (frames x 20, ROBOTIS order) at the sample
    ``times``, exceeds ``speed_threshold`` (rad/s). Runs of active frames
    shorter than ``min_frames`` are dropped; each run is labelled by the
    scheduled primitive it overlaps most.
    """
    speed = np.abs(np.gradient(q[:, ARM_INDICES], times, axis=0)).max(axis=1)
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
