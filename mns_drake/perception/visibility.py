"""How much of each action every camera can see.

From a side view a limb can be hidden behind the torso: no segmenter can
find a movement its camera does not show. Both measures come from the
renders themselves: the demonstrator is posed (kinematically) at
``samples`` points along each raise and every camera renders it.

- *Hidden action*: the view's preprocessed STSp frames (grey, downsampled)
  of consecutive poses are differenced; the visible motion of an action is
  the summed squared change (the raw-difference baseline's delta, over the
  whole path). An action is hidden from a view when that is below
  ``hidden_share`` of the view's median over the actions (views differ in
  scale: distance, what fills the frame).
- *Hidden boundary*: the camera's label image (each pixel the body it
  shows) counts the pixels of the moving limb (the bodies the action's
  joints move). A boundary is hidden when at its pose the view shows under
  ``hidden_share`` of the most it shows of that limb along the path: the
  far arm hanging behind the torso, whose raise starts out of sight.

A primitive that travels another's path backwards (a lower, its raise's)
shares its figures, its start being the other's end.
"""

from __future__ import annotations

import dataclasses

import numpy as np
from pydrake.systems.framework import DiagramBuilder

from mns_drake.areas.stsp import preprocess
from mns_drake.robot.darwin_op import JOINT_NAMES, NUM_JOINTS, mirror_matrix
from mns_drake.robot.repertoire import REST
from mns_drake.robot.scene import AddMirrorScene

# Default scenario: RLAF90 / LLAF90 from v3 0.04; the next smallest are
# 0.08 (RAR90 from v5) and 0.13 (LAR90 from v2). With the profiles at
# elevation 10 instead of 60, LAR90 from v2 was 0.00, LAR180 0.02. The
# moving limb at a boundary: 0 pixels (the far arm at rest from v2 and
# v5), else at least 0.20 of its most (v3, RLAF).
HIDDEN_SHARE = 0.05


@dataclasses.dataclass
class Visibility:
    """What ``measure_visibility`` rendered, per view and primitive."""
    # {view: {label: visible motion}} (the STSp frames' summed change).
    motion: dict
    # {view: {label: (start, end)}}: pixels of the moving limb at the
    # primitive's first and last pose over the most along its path (views
    # without a label image of their own are absent).
    limb_share: dict

    def hidden_actions(self, hidden_share: float = HIDDEN_SHARE) -> dict:
        """{view: [labels]}: the actions a view sees less than
        ``hidden_share`` of its median action's motion."""
        hidden = {}
        for view, per_label in self.motion.items():
            median = float(np.median(list(per_label.values())))
            hidden[view] = sorted(label for label, m in per_label.items()
                                  if m < hidden_share * median)
        return hidden

    def hidden_boundaries(self, hidden_share: float = HIDDEN_SHARE) -> dict:
        """{view: {"start": [labels], "end": [labels]}}: the primitives
        whose first (last) pose shows under ``hidden_share`` of the moving
        limb."""
        return {view: {side: sorted(label for label, shares in
                                    per_label.items()
                                    if shares[k] < hidden_share)
                       for k, side in enumerate(("start", "end"))}
                for view, per_label in self.limb_share.items()}


def measure_visibility(scenario, *, samples: int = 6) -> Visibility:
    """Renders every primitive of ``scenario``'s repertoire from every
    camera (its STSp preprocessing) and measures what each view sees of
    it."""
    builder = DiagramBuilder()
    scene = AddMirrorScene(
        builder, plant_config=scenario.plant, motion="kinematic", kp=1.0,
        kd=0.0, mirror_distance_m=scenario.robot.mirror_distance_m,
        demonstrator="twin", camera=scenario.camera,
        perspectives=scenario.perspectives, urdf=scenario.robot.urdf or None)
    builder.ExportInput(scene.desired_state["observer"], "q")
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()

    def render(port):
        return np.array(port.Eval(port.get_system().GetMyContextFromRoot(
            context)).data)

    plant, twin = scene.plant, scene.instances["twin"]
    head_tilt = scenario.robot.head_tilt_rad
    motion = {view: {} for view in scene.cameras}
    limb_share = {view: {} for view in scene.label_images}
    repertoire = scenario.repertoire.model()
    for label, reverse in _paths(repertoire):
        action = repertoire.action(label, head_tilt)
        # The twin moves the mirror of the observer's joints.
        moved = np.flatnonzero(mirror_matrix() @ (action.q_end
                                                  - action.q_start))
        limb = [int(b) for b in plant.GetBodiesKinematicallyAffectedBy(
            [plant.GetJointByName(JOINT_NAMES[i], twin).index()
             for i in moved])]
        frames = {view: [] for view in scene.cameras}
        pixels = {view: [] for view in scene.label_images}
        for phase in np.linspace(0.0, 1.0, samples):
            q = action.q_start + phase * (action.q_end - action.q_start)
            diagram.get_input_port().FixValue(
                context, np.concatenate([q, np.zeros(NUM_JOINTS)]))
            for view, port in scene.cameras.items():
                frames[view].append(preprocess(render(port), scenario.stsp))
            for view, port in scene.label_images.items():
                pixels[view].append(int(np.isin(render(port), limb).sum()))
        for view, xs in frames.items():
            energy = float(np.sum(np.diff(np.array(xs), axis=0) ** 2))
            motion[view][label] = energy
            if reverse:
                motion[view][reverse] = energy
        for view, n in pixels.items():
            most = max(max(n), 1)
            start, end = n[0] / most, n[-1] / most
            limb_share[view][label] = (start, end)
            if reverse:
                limb_share[view][reverse] = (end, start)
    return Visibility(motion, limb_share)


def _paths(repertoire) -> list:
    """(label, the label of its reverse or None) of every path rendered:
    the primitives that leave rest first, each with the primitive that
    travels its path backwards (a lower shares its raise's figures)."""
    labels = sorted(repertoire.labels, key=lambda label: repertoire
                    .primitives[label].start != REST)
    paths, covered = [], set()
    for label in labels:
        if label in covered:
            continue
        p = repertoire.primitives[label]
        reverse = next((other for other in labels if other not in covered
                        and other != label
                        and repertoire.primitives[other].start == p.end
                        and repertoire.primitives[other].end == p.start),
                       None)
        covered.update({label, reverse} - {None})
        paths.append((label, reverse))
    return paths
