"""The true primitives, from the sensed joint angles of whoever moved."""

from __future__ import annotations

import numpy as np

from mns_drake.diagram.phase_types import MnsDiagram
from mns_drake.intervals import frames, most_overlapping
from mns_drake.robot.actions import Segment, joint_segments
from mns_drake.robot.darwin_op import mirror_matrix


def mean(values) -> float:
    """The mean, 0 for no values (a table's empty cell: an accuracy of
    nothing found)."""
    return float(np.mean(values)) if len(values) else 0.0


def mean_or_none(values) -> float | None:
    """The mean, None for no values: an error or a fraction of what never
    happened (nothing imitated, nothing recognised) is not measured, and
    0 would read as the best value."""
    return float(np.mean(values)) if len(values) else None


def true_primitives(mns: MnsDiagram, context, scenario, actor: str):
    """(times, q in the observer's convention, joint-based truth) of the
    robot ``actor`` that performed the phase's schedule."""
    return truth_of(mns.log(context, f"{actor}.q_sensed"), mns.schedule,
                    scenario, actor)


def truth_of(q_sensed_log, schedule, scenario, actor: str):
    """``true_primitives`` of ``actor``'s logged sensed joint angles
    (times, q) and the phase's ``schedule``."""
    times, q = q_sensed_log
    if actor == "partner":
        # The partner moves the mirror of its command (an involution).
        q = q @ mirror_matrix().T
    g = scenario.ground_truth
    truth = joint_segments(times, q, schedule,
                           speed_threshold=g.speed_threshold_rad_s,
                           min_frames=g.min_frames)
    return times, q, truth


def true_label(first: int, last: int, truth: list[Segment]) -> str | None:
    """The true action overlapping frames ``first..last`` most, if any."""
    g = most_overlapping(frames(first, last), truth,
                         lambda g: frames(g.start, g.end))
    return g.label if g is not None else None
