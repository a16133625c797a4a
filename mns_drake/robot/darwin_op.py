"""DARwIn-OP facts the rest of the code needs: joint names, arm poses, mirror.

Joint vectors throughout mns-drake are in ROBOTIS servo-ID order
(``JOINT_NAMES``), not in the plant's internal position order; the plant
adapters in ``scene.py`` reorder explicitly. Pure numpy: no pydrake here.
"""

from __future__ import annotations

import pathlib

import numpy as np

URDF_PATH = pathlib.Path(__file__).resolve().parents[2] / "models" / \
    "darwin_op.urdf"

# ROBOTIS servo IDs 1..20, in order.
JOINT_NAMES = (
    "r_shoulder_pitch", "l_shoulder_pitch",
    "r_shoulder_roll", "l_shoulder_roll",
    "r_elbow", "l_elbow",
    "r_hip_yaw", "l_hip_yaw",
    "r_hip_roll", "l_hip_roll",
    "r_hip_pitch", "l_hip_pitch",
    "r_knee", "l_knee",
    "r_ankle_pitch", "l_ankle_pitch",
    "r_ankle_roll", "l_ankle_roll",
    "head_pan", "head_tilt",
)
NUM_JOINTS = len(JOINT_NAMES)
JOINT_INDEX = {name: i for i, name in enumerate(JOINT_NAMES)}

# The joints the arm primitives move (F5 learns on these).
ARM_JOINTS = ("r_shoulder_pitch", "l_shoulder_pitch", "r_shoulder_roll",
              "l_shoulder_roll", "r_elbow", "l_elbow")
ARM_INDICES = np.array([JOINT_INDEX[n] for n in ARM_JOINTS])

# Right-arm poses (shoulder_pitch_r, shoulder_roll_r, elbow_r) from the fact
# sheet; the left arm takes the negatives. Where a pose lies on or beyond a
# joint limit it is pulled inside the limits of *both* arms (so that the
# mirror twin can take it too): the roll of the hanging and front poses is
# -0.60 (limit -0.68: the arm hangs 10 deg out of the body's plane),
# overhead via the side is 2.20 (limits 2.30 right, 2.25 left), overhead
# via the front is 3.05 (limit 3.14).
STRAIGHT_ELBOW_R = -np.pi / 2
ARM_POSES_R = {
    "hanging": (0.0, -0.60, STRAIGHT_ELBOW_R),
    "forward90": (np.pi / 2, -0.60, STRAIGHT_ELBOW_R),
    "sideways90": (0.0, 0.785, STRAIGHT_ELBOW_R),
    "front180": (3.05, -0.60, STRAIGHT_ELBOW_R),
    "side180": (0.0, 2.20, STRAIGHT_ELBOW_R),
}

# Observer head pose while babbling: pan 0, and tilted up so the camera,
# which looks ~45 deg down at tilt 0, looks slightly down at the twin.
HEAD_TILT_DEFAULT = 0.66


def mirror_matrix() -> np.ndarray:
    """The signed permutation M with q_twin = M q_observer.

    The twin facing the observer shows its mirror image when its left joint
    takes minus the observer's right joint (and vice versa), head_pan takes
    minus the observer's and head_tilt the same (docs/robot.md).
    """
    M = np.zeros((NUM_JOINTS, NUM_JOINTS))
    for i, name in enumerate(JOINT_NAMES):
        if name == "head_pan":
            M[i, i] = -1.0
        elif name == "head_tilt":
            M[i, i] = 1.0
        else:
            other = ("l_" if name.startswith("r_") else "r_") + name[2:]
            M[i, JOINT_INDEX[other]] = -1.0
    return M


def rest_pose(head_tilt: float = HEAD_TILT_DEFAULT) -> np.ndarray:
    """Both arms hanging, elbows straight, legs straight, head level-ish."""
    q = np.zeros(NUM_JOINTS)
    set_arm(q, "r", ARM_POSES_R["hanging"])
    set_arm(q, "l", ARM_POSES_R["hanging"])
    q[JOINT_INDEX["head_tilt"]] = head_tilt
    return q


def set_arm(q: np.ndarray, side: str, pose_r) -> None:
    """Writes a right-arm pose (pitch, roll, elbow) into q for ``side``."""
    sign = 1.0 if side == "r" else -1.0
    for joint, value in zip(("shoulder_pitch", "shoulder_roll", "elbow"),
                            pose_r):
        q[JOINT_INDEX[f"{side}_{joint}"]] = sign * value
