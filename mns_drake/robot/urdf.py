"""Checking a replacement URDF before any diagram is built with it."""

from __future__ import annotations

import pathlib
import xml.etree.ElementTree as ET

import numpy as np
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import MultibodyPlant

from mns_drake.perception.body_parts import PARTS
from mns_drake.robot.darwin_op import JOINT_NAMES


def check_urdf(path) -> None:
    """Raises ``ValueError`` naming the problem of a replacement URDF:
    missing, malformed (with the line), or not a DARwIn-OP that the mirror
    and cameras can use (its 20 revolute joints as ROBOTIS names them, a
    ``head_camera`` link, the links of ``body_parts.PARTS``, positive
    masses, parsed by Drake)."""
    where = f"file '{path}'"
    file = pathlib.Path(path)
    if not file.is_file():
        raise ValueError(f"{where} does not exist")
    try:
        root = ET.parse(file).getroot()
    except ET.ParseError as e:
        line, column = e.position
        raise ValueError(f"{where} is not well-formed XML: line {line}, "
                         f"column {column}") from None
    joints = {j.get("name") for j in root.iter("joint")
              if j.get("type") == "revolute"}
    missing = [n for n in JOINT_NAMES if n not in joints]
    if root.tag != "robot" or missing:
        raise ValueError(f"{where} is not a DARwIn-OP model: missing the "
                         f"revolute joints {', '.join(missing)}")
    links = {link.get("name") for link in root.iter("link")}
    if "head_camera" not in links:
        raise ValueError(f"{where} has no 'head_camera' link")
    lacking = [part for part in PARTS if part not in links]
    if lacking:
        raise ValueError(f"{where} has no link of the body parts "
                         f"{', '.join(lacking)}")
    for link in root.iter("link"):
        for mass in link.iter("mass"):
            try:
                positive = float(mass.get("value", "nan")) > 0
            except ValueError:
                positive = False
            if not positive:
                raise ValueError(f"{where}: link '{link.get('name')}' "
                                 "has a mass that is not a number > 0")
    plant = MultibodyPlant(0.0)
    # Drake's parser needs a model instance besides the world's to report a
    # failure as an error rather than abort.
    plant.AddModelInstance("urdf_check")
    try:
        Parser(plant).AddModels(str(file))
    except RuntimeError as e:
        raise ValueError(f"{where}: {str(e).splitlines()[0]}") from None


def joint_limits(path, names) -> tuple[np.ndarray, np.ndarray]:
    """(lower, upper) position limits (rad) of the revolute joints
    ``names``, in that order, as the URDF at ``path`` gives them."""
    limits = {}
    for joint in ET.parse(path).getroot().iter("joint"):
        limit = joint.find("limit")
        if joint.get("type") == "revolute" and limit is not None:
            limits[joint.get("name")] = (float(limit.get("lower")),
                                         float(limit.get("upper")))
    missing = [n for n in names if n not in limits]
    if missing:
        raise ValueError(f"file '{path}' gives no limits for the joints "
                         f"{', '.join(missing)}")
    lower, upper = zip(*(limits[n] for n in names))
    return np.array(lower), np.array(upper)
