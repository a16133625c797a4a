"""How much of each action every camera can see.

From a side view a limb can be hidden behind the torso: no segmenter can
find a movement its camera does not show. This measures it from the
renders themselves: the demonstrator is posed (kinematically) at
``samples`` points along each raise, and the view's preprocessed STSp
frames (grey, downsampled) of consecutive poses are differenced. The
visible motion of an action in a view is the summed squared change (the
raw-difference baseline's delta, over the whole path); an action is
*hidden* from a view when that is below ``hidden_share`` of the view's
median over the actions (views differ in scale: distance, what fills the
frame). A lower travels the path of its raise backwards, so it
shares the raise's figure.
"""

from __future__ import annotations

import numpy as np
from pydrake.systems.framework import DiagramBuilder

from mns_drake.areas.stsp import preprocess
from mns_drake.robot.actions import LOWER_OF, RAISE_LABELS, make_action
from mns_drake.robot.darwin_op import NUM_JOINTS
from mns_drake.robot.scene import AddMirrorScene

# Default scenario: RLAF90 / LLAF90 from v3 0.04; the next smallest are
# 0.08 (RAR90 from v5) and 0.13 (LAR90 from v2). With the profiles at
# elevation 10 instead of 60, LAR90 from v2 was 0.00, LAR180 0.02.
HIDDEN_SHARE = 0.05


def visible_motion(scenario, *, samples: int = 6) -> dict:
    """{view: {label: visible motion}} for every Table 1 label and every
    camera of ``scenario`` (its STSp preprocessing)."""
    builder = DiagramBuilder()
    scene = AddMirrorScene(
        builder, plant_config=scenario.plant, motion="kinematic", kp=1.0,
        kd=0.0, mirror_distance_m=scenario.robot.mirror_distance_m,
        demonstrator="twin", camera=scenario.camera,
        perspectives=scenario.perspectives)
    builder.ExportInput(scene.desired_state["observer"], "q")
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    head_tilt = scenario.robot.head_tilt_rad
    result = {view: {} for view in scene.cameras}
    for label in RAISE_LABELS:
        action = make_action(label, head_tilt)
        frames = {view: [] for view in scene.cameras}
        for phase in np.linspace(0.0, 1.0, samples):
            q = action.q_start + phase * (action.q_end - action.q_start)
            diagram.get_input_port().FixValue(
                context, np.concatenate([q, np.zeros(NUM_JOINTS)]))
            for view, port in scene.cameras.items():
                image = port.Eval(port.get_system().GetMyContextFromRoot(
                    context)).data
                frames[view].append(preprocess(np.array(image),
                                               scenario.stsp))
        for view, xs in frames.items():
            energy = float(np.sum(np.diff(np.array(xs), axis=0) ** 2))
            result[view][label] = result[view][LOWER_OF[label]] = energy
    return result


def hidden_actions(motion: dict, *,
                   hidden_share: float = HIDDEN_SHARE) -> dict:
    """{view: [labels]}: the actions a view sees less than
    ``hidden_share`` of its median action's motion."""
    hidden = {}
    for view, per_label in motion.items():
        median = float(np.median(list(per_label.values())))
        hidden[view] = sorted(label for label, m in per_label.items()
                              if m < hidden_share * median)
    return hidden
