"""Writes ``models/darwin_op.urdf`` from the DARwIn-OP fact sheet.

The robot is written by a program rather than by hand so that the right side
is, by construction, the mirror image of the left (negate y and the roll of
every rpy), and every inertia follows from its link's mass and box size
(one public URDF has inertias off by 1000x). ``tests/test_urdf.py`` fails
when the checked-in URDF differs from what this program writes.

Run ``python models/make_darwin_op_urdf.py`` after editing the tables.
"""

from __future__ import annotations

import math
import pathlib
import sys

# Colours (rgba): a dark torso, a light head, light legs, and left and right
# arms of different hues so that a camera can tell them apart.
COLOURS = {
    "torso": (0.15, 0.15, 0.18, 1.0),
    "head": (0.85, 0.85, 0.88, 1.0),
    "eyes": (0.05, 0.05, 0.05, 1.0),
    "neck": (0.30, 0.30, 0.33, 1.0),
    "l_arm": (0.25, 0.55, 0.95, 1.0),
    "r_arm": (0.95, 0.55, 0.15, 1.0),
    "l_hand": (0.55, 0.80, 1.00, 1.0),
    "r_hand": (1.00, 0.80, 0.35, 1.0),
    "leg": (0.75, 0.75, 0.78, 1.0),
}

# Actuators (Dynamixel MX-28): stall torque, datasheet speed, damping.
EFFORT_NM = 2.5
VELOCITY_RAD_S = 5.7
DAMPING = 0.002

# Side-dependent joints, given for the LEFT side as in the fact sheet:
# name, parent, child, xyz, rpy, axis (left), axis (right),
# limits (left), limits (right).
SIDE_JOINTS = [
    ("shoulder_pitch", "torso", "shoulder", (0, 0.082, 0), (0, 0, 0),
     (0, 1, 0), (0, -1, 0), (-3.14, 2.85), (-3.14, 3.14)),
    ("shoulder_roll", "shoulder", "upper_arm", (0, 0, -0.016),
     (math.pi / 4, 0, 0), (-1, 0, 0), (-1, 0, 0), (-2.25, 0.77), (-0.68, 2.30)),
    ("elbow", "upper_arm", "forearm", (0.016, 0, -0.060), (0, 0, 0),
     (0, 1, 0), (0, -1, 0), (-1.18, 1.63), (-1.65, 1.16)),
    ("hip_yaw", "torso", "hip_yaw", (-0.005, 0.037, -0.1222), (0, 0, 0),
     (0, 0, -1), (0, 0, -1), (-0.69, 2.50), (-2.42, 0.66)),
    ("hip_roll", "hip_yaw", "hip_roll", (0, 0, 0), (0, 0, 0),
     (-1, 0, 0), (-1, 0, 0), (-1.00, 0.93), (-1.01, 1.01)),
    ("hip_pitch", "hip_roll", "thigh", (0, 0, 0), (0, 0, 0),
     (0, -1, 0), (0, 1, 0), (-0.50, 1.68), (-1.77, 0.45)),
    ("knee", "thigh", "shin", (0, 0, -0.093), (0, 0, 0),
     (0, -1, 0), (0, 1, 0), (-2.25, 0.03), (-0.02, 2.25)),
    ("ankle_pitch", "shin", "ankle", (0, 0, -0.093), (0, 0, 0),
     (0, 1, 0), (0, -1, 0), (-1.39, 1.22), (-1.24, 1.38)),
    ("ankle_roll", "ankle", "foot", (0, 0, 0), (0, 0, 0),
     (1, 0, 0), (1, 0, 0), (-1.02, 0.60), (-0.68, 1.04)),
]

# Links given for the LEFT side: mass (kg), CoM, and boxes (centre, size).
# A box centre of None puts it at the CoM.
SIDE_LINKS = {
    "shoulder": (0.0259, (0, 0, -0.008), [(None, (0.044, 0.027, 0.022))]),
    "upper_arm": (0.1684, (0.001, 0.001, -0.036), [
        ((0, 0, -0.019), (0.040, 0.036, 0.044)),
        ((0.003, 0, -0.060), (0.051, 0.036, 0.036))]),
    "forearm": (0.0593, (0.046, 0.007, -0.014), [
        ((0.073, 0.0075, -0.016), (0.113, 0.027, 0.036))]),
    "hip_yaw": (0.0271, (0.0005, 0, 0.018), [(None, (0.050, 0.022, 0.028))]),
    "hip_roll": (0.1671, (-0.018, 0, -0.014), [(None, (0.077, 0.036, 0.043))]),
    "thigh": (0.1190, (0.001, 0, -0.063), [
        ((0.006, 0, -0.058), (0.042, 0.053, 0.035))]),
    "shin": (0.0703, (0.0065, 0, -0.054), [
        ((-0.001, 0, -0.058), (0.041, 0.064, 0.034))]),
    "ankle": (0.1671, (-0.019, 0, 0.014), [(None, (0.083, 0.036, 0.045))]),
    "foot": (0.0795, (-0.0005, 0.0095, -0.026), [
        ((-0.001, 0.011, -0.027), (0.105, 0.066, 0.013))]),
}

# The hand: the last 0.03 m of the forearm, a lighter shade, so a camera
# sees where the arm ends. Its tip is 0.130 m from the elbow axis.
HAND_BOX = ((0.115, 0.0075, -0.016), (0.030, 0.029, 0.038))

HEAD_CAMERA_XYZ = (0.036, 0, 0.033)


def _f(values) -> str:
    return " ".join(f"{v:.6g}" for v in values)


def _box_inertia(mass, size):
    a, b, c = size
    return (mass / 12 * (b * b + c * c), mass / 12 * (a * a + c * c),
            mass / 12 * (a * a + b * b))


def _bounding_size(boxes):
    lo = [min(c[i] - s[i] / 2 for c, s in boxes) for i in range(3)]
    hi = [max(c[i] + s[i] / 2 for c, s in boxes) for i in range(3)]
    return tuple(h - l for l, h in zip(lo, hi))


def _link(name, mass, com, visuals, inertia_size, colour):
    ixx, iyy, izz = _box_inertia(mass, inertia_size)
    lines = [f'  <link name="{name}">',
             "    <inertial>",
             f'      <origin xyz="{_f(com)}" rpy="0 0 0"/>',
             f'      <mass value="{mass:.6g}"/>',
             f'      <inertia ixx="{ixx:.6g}" ixy="0" ixz="0" iyy="{iyy:.6g}"'
             f' iyz="0" izz="{izz:.6g}"/>',
             "    </inertial>"]
    for i, (geometry, xyz, rpy, rgba) in enumerate(visuals):
        rgba = rgba or colour
        lines += [f'    <visual name="{name}_visual{i}">',
                  f'      <origin xyz="{_f(xyz)}" rpy="{_f(rpy)}"/>',
                  f"      <geometry>{geometry}</geometry>",
                  f'      <material name="{name}_material{i}">'
                  f'<color rgba="{_f(rgba)}"/></material>',
                  "    </visual>"]
    lines.append("  </link>")
    return lines


def _box(size):
    return f'<box size="{_f(size)}"/>'


def _joint(name, parent, child, xyz, rpy, axis, limits):
    lo, hi = limits
    return [f'  <joint name="{name}" type="revolute">',
            f'    <parent link="{parent}"/>',
            f'    <child link="{child}"/>',
            f'    <origin xyz="{_f(xyz)}" rpy="{_f(rpy)}"/>',
            f'    <axis xyz="{_f(axis)}"/>',
            f'    <limit lower="{lo}" upper="{hi}" effort="{EFFORT_NM}"'
            f' velocity="{VELOCITY_RAD_S}"/>',
            f'    <dynamics damping="{DAMPING}"/>',
            "  </joint>",
            f'  <transmission name="{name}_transmission">',
            "    <type>transmission_interface/SimpleTransmission</type>",
            f'    <joint name="{name}">',
            "      <hardwareInterface>PositionJointInterface</hardwareInterface>",
            "    </joint>",
            f'    <actuator name="{name}_motor">',
            "      <mechanicalReduction>1</mechanicalReduction>",
            "    </actuator>",
            "  </transmission>"]


def _mirror(v):
    return (v[0], -v[1], v[2])


def make_urdf() -> str:
    lines = ['<?xml version="1.0"?>',
             "<!-- Generated by models/make_darwin_op_urdf.py from"
             " the DARwIn-OP fact sheet; do not edit by hand. -->",
             '<robot name="darwin_op"'
             ' xmlns:drake="http://drake.mit.edu">']
    # Torso, neck and head are on the midplane.
    lines += _link("torso", 0.9756, (-0.050, 0, -0.080),
                   [(_box((0.102, 0.109, 0.106)), (-0.0235, 0, -0.0353),
                     (0, 0, 0), None)],
                   (0.102, 0.109, 0.106), COLOURS["torso"])
    lines += _link("neck", 0.0244, (-0.001, 0.001, -0.017),
                   [(_box((0.022, 0.044, 0.043)), (0, 0, -0.009), (0, 0, 0),
                     None)],
                   (0.022, 0.044, 0.043), COLOURS["neck"])
    lines += _link("head", 0.1580, (0.008, 0, 0.019),
                   [('<drake:capsule radius="0.042" length="0.018"/>',
                     (-0.012, 0, 0.022), (0, math.pi / 2, 0), None),
                    (_box((0.012, 0.060, 0.014)), (0.034, 0, 0.032),
                     (0, 0, 0), COLOURS["eyes"])],
                   (0.102, 0.084, 0.084), COLOURS["head"])
    lines += ['  <link name="head_camera"/>']
    lines += _joint("head_pan", "torso", "neck", (0, 0, 0.051), (0, 0, 0),
                    (0, 0, 1), (-1.81, 1.81))
    lines += _joint("head_tilt", "neck", "head", (0, 0, 0),
                    (0, math.pi / 4, 0), (0, -1, 0), (-0.36, 0.94))
    # The head camera frame follows Drake's camera convention (+Z along the
    # view, +X to the image right, +Y to the image bottom) and looks along
    # the head's +X.
    lines += ['  <joint name="head_camera_mount" type="fixed">',
              '    <parent link="head"/>',
              '    <child link="head_camera"/>',
              f'    <origin xyz="{_f(HEAD_CAMERA_XYZ)}"'
              f' rpy="{_f((-math.pi / 2, 0, -math.pi / 2))}"/>',
              "  </joint>"]
    for side in ("l", "r"):
        flip = (lambda v: v) if side == "l" else _mirror
        for link, (mass, com, boxes) in SIDE_LINKS.items():
            boxes = [(com if c is None else c, s) for c, s in boxes]
            limb = "arm" if link in ("shoulder", "upper_arm", "forearm") \
                else "leg"
            colour = COLOURS[f"{side}_arm"] if limb == "arm" else COLOURS["leg"]
            visuals = [(_box(s), flip(c), (0, 0, 0), None) for c, s in boxes]
            if link == "forearm":
                visuals.append((_box(HAND_BOX[1]), flip(HAND_BOX[0]),
                                (0, 0, 0), COLOURS[f"{side}_hand"]))
            lines += _link(f"{side}_{link}", mass, flip(com), visuals,
                           _bounding_size(boxes), colour)
        for (name, parent, child, xyz, rpy, axis_l, axis_r,
             lim_l, lim_r) in SIDE_JOINTS:
            parent = parent if parent == "torso" else f"{side}_{parent}"
            if side == "l":
                lines += _joint(f"l_{name}", parent, f"l_{child}", xyz, rpy,
                                axis_l, lim_l)
            else:
                lines += _joint(f"r_{name}", parent, f"r_{child}",
                                _mirror(xyz), (-rpy[0], rpy[1], -rpy[2]),
                                axis_r, lim_r)
    lines.append("</robot>")
    return "\n".join(lines) + "\n"


URDF_PATH = pathlib.Path(__file__).with_name("darwin_op.urdf")

if __name__ == "__main__":
    URDF_PATH.write_text(make_urdf())
    print(f"wrote {URDF_PATH}", file=sys.stderr)
