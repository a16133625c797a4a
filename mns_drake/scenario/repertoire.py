"""The scenario's repertoire: poses and primitives as data.

The built-in file (``repertoires/table1.yaml``, ``robot.repertoire``)
holds the paper's Table 1;
a scenario's ``repertoire:`` adds poses and primitives to it (Drake's
loader merges maps into their defaults), e.g.::

    repertoire:
      poses:
        r_elbow_bent: {r_shoulder_roll: 0.785, r_elbow: -0.5}
      primitives:
        RBE: {description: Right Elbow Bend, start: r_sideways90,
              end: r_elbow_bent}
        RUE: {description: Right Elbow Unbend, start: r_elbow_bent,
              end: r_sideways90}
      behaviours:
        elbow_wave: {primitives: [RAR90, RBE, RUE, RBE, RUE, RAL90]}

(No ``from __future__ import annotations``: ``yaml_load_typed`` reads
the fields' types.)
"""

import dataclasses

from mns_drake.robot.darwin_op import JOINT_NAMES
from mns_drake.robot.repertoire import (
    REST,
    Behaviour,
    Primitive,
    Repertoire,
    table1,
)


@dataclasses.dataclass
class PrimitiveConfig:
    """A primitive: a move from pose ``start`` to pose ``end`` (``rest``
    is every repertoire's), drawn ``duration_range_s`` long (empty: the
    babbling's ``duration_range_s``)."""
    description: str = ""
    start: str = "rest"
    end: str = "rest"
    duration_range_s: list[float] = dataclasses.field(default_factory=list)


@dataclasses.dataclass
class BehaviourConfig:
    """A behaviour: the labels of the primitives it chains, from rest back
    to rest, each starting where the one before it ended."""
    description: str = ""
    primitives: list[str] = dataclasses.field(default_factory=list)


# A pose: an angle (radians) for each joint it changes, by its ROBOTIS
# name; a joint left None stays at rest.
PoseConfig = dataclasses.make_dataclass(
    "PoseConfig", [(name, float | None, None)
                   for name in JOINT_NAMES])
PoseConfig.__doc__ = ("A pose: the angles (radians) of the joints it "
                      "changes; a joint left None stays at rest.")


def pose_joints(pose) -> dict:
    """Joint name -> angle of the joints ``pose`` changes."""
    return {name: value for name, value in dataclasses.asdict(pose).items()
            if value is not None}


@dataclasses.dataclass
class RepertoireConfig:
    """Poses (name -> ``PoseConfig``), primitives (label ->
    ``PrimitiveConfig``, in the order the reports list them) and
    behaviours (name -> ``BehaviourConfig``)."""
    poses: dict[str, PoseConfig] = dataclasses.field(default_factory=dict)
    primitives: dict[str, PrimitiveConfig] = dataclasses.field(
        default_factory=dict)
    behaviours: dict[str, BehaviourConfig] = dataclasses.field(
        default_factory=dict)

    def model(self) -> Repertoire:
        """The ``Repertoire`` these records describe (checked)."""
        return _model(self)


def builtin_repertoire() -> RepertoireConfig:
    """Table 1's repertoire (``robot.repertoire.table1``) as records."""
    return config_of(table1())


def config_of(repertoire: Repertoire) -> RepertoireConfig:
    """The records of ``repertoire`` (its rest pose is implied)."""
    return RepertoireConfig(
        poses={name: PoseConfig(**joints) for name, joints
               in repertoire.poses.items() if name != REST},
        primitives={label: PrimitiveConfig(
            p.description, p.start, p.end, list(p.duration_range_s))
            for label, p in repertoire.primitives.items()},
        behaviours={name: BehaviourConfig(b.description, list(b.primitives))
                    for name, b in repertoire.behaviours.items()})


def _model(config: RepertoireConfig) -> Repertoire:
    return Repertoire({name: pose_joints(pose) for name, pose
                       in config.poses.items()}, {
        label: Primitive(label, p.description, p.start, p.end,
                         tuple(p.duration_range_s))
        for label, p in config.primitives.items()}, {
        name: Behaviour(name, b.description, tuple(b.primitives))
        for name, b in config.behaviours.items()})
