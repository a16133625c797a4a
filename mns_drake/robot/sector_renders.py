"""The twin seen from a sector of viewpoints, rendered kinematically: what
a channel's part detector learns from, for its tests and benchmark
(``learning/body_part_detector.py``)."""

from __future__ import annotations

import dataclasses

import numpy as np
from pydrake.systems.framework import DiagramBuilder

from mns_drake.perception.body_parts import PARTS
from mns_drake.robot.actions import RAISE_LABELS, make_action
from mns_drake.robot.darwin_op import NUM_JOINTS
from mns_drake.robot.scene import AddMirrorScene
from mns_drake.scenario import Perspective, load_scenario


@dataclasses.dataclass
class SectorRenders:
    """[(depth, labels)] of the fitting cameras and of the test camera,
    the label values of the parts and of all the twin's bodies."""
    fit: list
    test: list
    part_labels: list
    body_labels: list


def render_sector(n_cameras: int = 12, poses: int = 10, seed: int = 0,
                  centre=(45.0, 10.0), test=(55.0, 18.0)) -> SectorRenders:
    """The twin at random points of random raises, from ``n_cameras``
    within +/-20 deg azimuth and +/-12 elevation of ``centre`` (azimuth,
    elevation; as the moving camera sees it while babbling) and from a
    ``test`` camera never used to fit."""
    scenario = load_scenario([])
    rng = np.random.default_rng(seed)
    cameras = [Perspective(name=f"t{i}",
                           azimuth_deg=centre[0] + rng.uniform(-20, 20),
                           elevation_deg=centre[1] + rng.uniform(-12, 12))
               for i in range(n_cameras)]
    seen = Perspective(name="test", azimuth_deg=test[0],
                       elevation_deg=test[1])
    builder = DiagramBuilder()
    scene = AddMirrorScene(
        builder, plant_config=scenario.plant, motion="kinematic", kp=1.0,
        kd=0.0, mirror_distance_m=0.4, demonstrator="twin",
        camera=scenario.camera, perspectives=cameras + [seen])
    builder.ExportInput(scene.desired_state["observer"])
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    twin = scene.instances["twin"]

    def render(port):
        return np.array(port.Eval(port.get_system().GetMyContextFromRoot(
            context)).data)[..., 0]

    out = SectorRenders([], [], [
        int(scene.plant.GetBodyByName(p, twin).index()) for p in PARTS],
        [int(b) for b in scene.plant.GetBodyIndices(twin)])
    for _ in range(poses):
        action = make_action(RAISE_LABELS[rng.integers(12)], 0.66)
        q = action.q_start + rng.uniform() * (action.q_end - action.q_start)
        diagram.get_input_port().FixValue(
            context, np.concatenate([q, np.zeros(NUM_JOINTS)]))
        for p in cameras + [seen]:
            (out.test if p is seen else out.fit).append(
                (render(scene.depth_images[p.name]),
                 render(scene.label_images[p.name])))
    return out
