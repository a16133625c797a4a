"""A repertoire: named poses and the primitives that move between them.

A pose names the joints it changes (ROBOTIS names, radians); every other
joint stays at rest (``darwin_op.rest_pose``). A primitive moves from one
pose to another (``rest`` is a pose of every repertoire). The built-in
repertoire is the paper's Table 1 (``repertoires/table1.yaml``); a
scenario adds poses and primitives of its own (``scenario.repertoire``).

Babbling walks the pose graph (``Repertoire.walk``): every primitive
starts where the last one ended. A behaviour is a named chain of
primitives from rest back to rest (the paper's Discussion: "a new
behaviour could be created from a combination of two or more motion
primitives"), performed without pauses. Pure numpy: no pydrake here.
"""

from __future__ import annotations

import dataclasses
import functools
import pathlib

import numpy as np
import yaml

from mns_drake.robot.darwin_op import (
    ARM_INDICES,
    HEAD_TILT_DEFAULT,
    JOINT_INDEX,
    JOINT_NAMES,
    mirror_matrix,
    rest_pose,
)

REST = "rest"
# The longest behaviour: what the observer imitates as one movement is a
# vector of this many motor classes (areas/events.py, MotorSequence).
MAX_BEHAVIOUR_PRIMITIVES = 8
TABLE1_PATH = pathlib.Path(__file__).resolve().parents[2] / "repertoires" \
    / "table1.yaml"


def table1() -> Repertoire:
    """The built-in repertoire: the paper's Table 1, read from its file."""
    return _read(TABLE1_PATH)


@functools.cache
def _read(path: pathlib.Path) -> Repertoire:
    data = yaml.safe_load(path.read_text())
    return Repertoire(data.get("poses") or {}, {
        label: Primitive(label, p.get("description", ""),
                         p.get("start", REST), p.get("end", REST),
                         tuple(p.get("duration_range_s", ())))
        for label, p in (data.get("primitives") or {}).items()}, {
        name: Behaviour(name, b.get("description", ""),
                        tuple(b.get("primitives", ())))
        for name, b in (data.get("behaviours") or {}).items()})


class RepertoireError(ValueError):
    """A repertoire that names an unknown joint or pose, leaves a joint's
    limits, or has a primitive no walk from rest reaches or comes back
    from: ``field`` names where (``repertoire.poses.NAME.JOINT``, say)."""

    def __init__(self, field: str, message: str):
        super().__init__(f"{field}: {message}")
        self.field, self.message = field, message


@dataclasses.dataclass(frozen=True)
class Primitive:
    """A move from pose ``start`` to pose ``end``; ``duration_range_s``
    (empty: the babbling's) is the range its duration is drawn from."""
    label: str
    description: str
    start: str
    end: str
    duration_range_s: tuple = ()


@dataclasses.dataclass(frozen=True)
class Behaviour:
    """A named chain of primitives (labels), from rest back to rest, each
    starting at the pose the one before it ended."""
    name: str
    description: str
    primitives: tuple


@dataclasses.dataclass(frozen=True)
class Action:
    """A primitive's start and end joint angles (ROBOTIS order)."""
    label: str
    description: str
    q_start: np.ndarray
    q_end: np.ndarray


class Repertoire:
    """Poses (name -> {joint name: angle}), primitives (label ->
    ``Primitive``, in the order reports list them) and behaviours (name ->
    ``Behaviour``). Checked on construction: every joint, pose and
    primitive named exists, every primitive lies on a walk from rest back
    to rest, and every behaviour is a chain from rest to rest that no
    other behaviour repeats."""

    def __init__(self, poses: dict, primitives: dict,
                 behaviours: dict | None = None):
        self.poses = {REST: {}, **{name: dict(joints) for name, joints
                                   in poses.items()}}
        self.primitives = dict(primitives)
        self.behaviours = dict(behaviours or {})
        self._check()
        self._check_behaviours()

    def __eq__(self, other):
        return isinstance(other, Repertoire) and (
            self.poses, self.primitives, self.behaviours) == (
            other.poses, other.primitives, other.behaviours)

    def __hash__(self):
        return hash(tuple(self.primitives))

    @property
    def labels(self) -> tuple:
        return tuple(self.primitives)

    def pose(self, name: str, head_tilt: float = HEAD_TILT_DEFAULT):
        """Pose ``name``'s joint angles (ROBOTIS order): rest with its
        joints set."""
        q = rest_pose(head_tilt)
        for joint, angle in self.poses[name].items():
            q[JOINT_INDEX[joint]] = angle
        return q

    def action(self, label: str, head_tilt: float = HEAD_TILT_DEFAULT):
        """The ``Action`` of primitive ``label``."""
        if label not in self.primitives:
            raise ValueError(f"unknown action label {label!r}; allowed: "
                             f"{', '.join(self.primitives)}")
        p = self.primitives[label]
        return Action(label, p.description, self.pose(p.start, head_tilt),
                      self.pose(p.end, head_tilt))

    def exits(self, pose: str) -> list:
        """The primitives that start at ``pose``, in the repertoire's
        order."""
        return [label for label, p in self.primitives.items()
                if p.start == pose]

    def moved_joints(self) -> np.ndarray:
        """The joints (ROBOTIS indices) F5 learns and the joint-based
        truth reads: the arms' and every joint a pose changes."""
        moved = {JOINT_INDEX[j] for joints in self.poses.values()
                 for j in joints}
        return np.array(sorted(moved | set(ARM_INDICES.tolist())))

    def check_limits(self, lower, upper, head_tilt: float) -> None:
        """Every pose within the joint limits ``lower``/``upper`` (ROBOTIS
        order) for the robot and for its mirror twin, which takes the
        mirrored joints."""
        M = mirror_matrix()
        for name in self.poses:
            q = self.pose(name, head_tilt)
            for qq in (q, M @ q):
                bad = np.flatnonzero((qq < lower) | (qq > upper))
                if bad.size:
                    i = bad[0]
                    joint = JOINT_NAMES[i] if qq is q else JOINT_NAMES[
                        int(np.flatnonzero(M[i])[0])]
                    twin = "" if qq is q else " (as the mirror twin takes it)"
                    raise RepertoireError(
                        f"repertoire.poses.{name}.{joint}",
                        f"{q[JOINT_INDEX[joint]]:.4g} is beyond the joint's "
                        f"limits{twin} [{lower[i]:.4g}, {upper[i]:.4g}]")

    def walk(self, labels, repetitions: int, rng) -> list:
        """A babbling order: excursions from rest, each primitive among
        ``labels`` that leaves rest (or leads to one of ``labels``)
        ``repetitions`` times in a random order; from the pose an
        excursion reaches it goes on by that pose's exit performed least
        so far (the first on a tie) until it is back at rest."""
        starts = self._excursion_starts(labels)
        order = [s for s in starts for _ in range(repetitions)]
        rng.shuffle(order)
        performed = dict.fromkeys(self.primitives, 0)
        walk = []
        for first in order:
            label = first
            while True:
                walk.append(label)
                performed[label] += 1
                pose = self.primitives[label].end
                if pose == REST:
                    break
                label = min(self.exits(pose), key=performed.__getitem__)
        return walk

    def random_chain(self, rng, excursions: int, starts=None) -> tuple:
        """A chain of ``excursions`` random excursions from rest back to
        rest (each exit drawn uniformly; from rest, among ``starts`` if
        given), which may or may not be a behaviour's."""
        chain = []
        for _ in range(excursions):
            pose = REST
            while True:
                exits = self.exits(pose)
                if pose == REST and starts is not None:
                    exits = [e for e in exits if e in starts] or exits
                label = exits[int(rng.integers(len(exits)))]
                chain.append(label)
                pose = self.primitives[label].end
                if pose == REST:
                    break
        return tuple(chain)

    def behaviour_of(self, chain) -> str | None:
        """The behaviour whose primitives are ``chain``, if any."""
        return next((name for name, b in self.behaviours.items()
                     if b.primitives == tuple(chain)), None)

    def _excursion_starts(self, labels) -> list:
        # A primitive that does not leave rest brings in the first exit
        # of rest from which it is reached.
        starts = []
        for label in labels:
            if label not in self.primitives:
                raise ValueError(f"unknown action label {label!r}; allowed:"
                                 f" {', '.join(self.primitives)}")
            start = label if self.primitives[label].start == REST else next(
                s for s in self.exits(REST)
                if self.primitives[label].start in self._reached(s))
            if start not in starts:
                starts.append(start)
        return sorted(starts, key=self.labels.index)

    def _reached(self, first: str) -> set:
        """The poses reached from primitive ``first``'s end before rest."""
        seen, todo = set(), [self.primitives[first].end]
        while todo:
            pose = todo.pop()
            if pose in seen or pose == REST:
                continue
            seen.add(pose)
            todo += [self.primitives[e].end for e in self.exits(pose)]
        return seen

    def _check(self) -> None:
        for name, joints in self.poses.items():
            for joint in joints:
                if joint not in JOINT_INDEX:
                    raise RepertoireError(
                        f"repertoire.poses.{name}", f"unknown joint "
                        f"{joint!r}; allowed: {', '.join(JOINT_NAMES)}")
        for label, p in self.primitives.items():
            for end in ("start", "end"):
                if getattr(p, end) not in self.poses:
                    raise RepertoireError(
                        f"repertoire.primitives.{label}.{end}",
                        f"unknown pose {getattr(p, end)!r}; allowed: "
                        f"{', '.join(self.poses)}")
            if p.start == p.end:
                raise RepertoireError(f"repertoire.primitives.{label}",
                                      "starts and ends at the same pose")
        reached = {pose for s in self.exits(REST) for pose in self._reached(s)}
        for label, p in self.primitives.items():
            if p.start != REST and p.start not in reached:
                raise RepertoireError(
                    f"repertoire.primitives.{label}", "no walk from rest "
                    f"reaches its start pose {p.start!r}")
        for pose in reached:
            if REST not in self._homeward(pose):
                raise RepertoireError(
                    f"repertoire.poses.{pose}", "no primitive leads from it "
                    "back to rest")

    def _check_behaviours(self) -> None:
        chains = {}
        for name, b in self.behaviours.items():
            field = f"repertoire.behaviours.{name}.primitives"
            if not 2 <= len(b.primitives) <= MAX_BEHAVIOUR_PRIMITIVES:
                raise RepertoireError(
                    field, "a behaviour chains 2 to "
                    f"{MAX_BEHAVIOUR_PRIMITIVES} primitives, not "
                    f"{len(b.primitives)}")
            pose = REST
            for i, label in enumerate(b.primitives):
                if label not in self.primitives:
                    raise RepertoireError(
                        f"{field}[{i}]", f"unknown primitive {label!r}; "
                        f"allowed: {', '.join(self.primitives)}")
                p = self.primitives[label]
                if p.start != pose:
                    raise RepertoireError(
                        f"{field}[{i}]", f"{label} starts at {p.start!r}, "
                        f"not where the chain is ({pose!r})")
                pose = p.end
            if pose != REST:
                raise RepertoireError(field, f"ends at {pose!r}; a "
                                      "behaviour ends at rest")
            if b.primitives in chains:
                raise RepertoireError(field, "the same chain as behaviour "
                                      f"{chains[b.primitives]!r}")
            chains[b.primitives] = name

    def _homeward(self, pose: str) -> set:
        seen, todo = set(), [pose]
        while todo:
            p = todo.pop()
            if p in seen:
                continue
            seen.add(p)
            if p != REST:
                todo += [self.primitives[e].end for e in self.exits(p)]
        return seen
