"""Forward kinematics of the arm poses in the fact sheet, and the mirror."""

import unittest

import numpy as np
from pydrake.geometry import Role
from pydrake.math import RigidTransform
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.framework import DiagramBuilder

from mns_drake.robot.darwin_op import JOINT_NAMES, NUM_JOINTS
from mns_drake.robot.scene import AddDarwinOp, AddMirrorScene
from mns_drake.scenario import Scenario

# docs/robot.md: (pitch_r, roll_r, elbow_r) -> hand tip in the torso
# frame, the tip taken 0.130 m along the forearm from the elbow axis.
FACT_SHEET_FK = [
    ((0, 0, 0), (0.146, -0.124, -0.058)),
    ((0, -0.785, -1.571), (0.016, -0.082, -0.206)),
    ((1.571, -0.785, -1.571), (0.206, -0.082, 0.016)),
    ((0, 0.785, -1.571), (0.016, -0.272, -0.016)),
    ((0, 2.356, -1.571), (0.016, -0.082, 0.174)),
    ((3.14, -0.785, -1.571), (-0.016, -0.082, 0.206)),
]
HAND_TIP = np.array([0.130, 0.0, 0.0])


class TestArmKinematics(unittest.TestCase):
    def setUp(self):
        self.plant = MultibodyPlant(0.0)
        self.robot = AddDarwinOp(self.plant, name="robot",
                                 X_WT=RigidTransform())
        self.plant.Finalize()
        self.context = self.plant.CreateDefaultContext()

    def hand_tip(self, side, pitch, roll, elbow):
        for joint, value in zip(("shoulder_pitch", "shoulder_roll", "elbow"),
                                (pitch, roll, elbow)):
            self.plant.GetJointByName(f"{side}_{joint}", self.robot) \
                .set_angle(self.context, value)
        forearm = self.plant.GetBodyByName(f"{side}_forearm", self.robot)
        return self.plant.CalcPointsPositions(
            self.context, forearm.body_frame(), HAND_TIP,
            self.plant.world_frame()).ravel()

    def test_right_arm_poses_put_the_hand_where_the_sheet_says(self):
        for pose, expected in FACT_SHEET_FK:
            np.testing.assert_allclose(self.hand_tip("r", *pose), expected,
                                       atol=0.002, err_msg=str(pose))

    def test_left_arm_with_negated_values_is_the_mirror_image(self):
        for pose, expected in FACT_SHEET_FK:
            np.testing.assert_allclose(
                self.hand_tip("l", *(-np.array(pose))),
                np.array(expected) * [1, -1, 1], atol=0.002, err_msg=str(pose))

    def test_qualitative_poses(self):
        shoulder_z = 0.0
        hanging = self.hand_tip("r", 0, -0.785, -1.571)
        forward = self.hand_tip("r", 1.571, -0.785, -1.571)
        sideways = self.hand_tip("r", 0, 0.785, -1.571)
        overhead = self.hand_tip("r", 3.14, -0.785, -1.571)
        self.assertLess(hanging[2], shoulder_z - 0.15)          # below
        self.assertGreater(forward[0], 0.15)                     # in front
        self.assertAlmostEqual(forward[2], shoulder_z, delta=0.03)
        self.assertLess(sideways[1], -0.15)                      # to the side
        self.assertAlmostEqual(sideways[2], shoulder_z, delta=0.03)
        self.assertGreater(overhead[2], 0.051 + 0.06)            # above head


class TestMirrorTwin(unittest.TestCase):
    """The twin's geometry is the reflection of the observer's across the
    mirror plane x = d, for random poses within the joint limits."""

    def test_twin_geometry_is_the_reflection_of_the_observer(self):
        scenario = Scenario()
        d = scenario.robot.mirror_distance_m
        builder = DiagramBuilder()
        scene = AddMirrorScene(
            builder, plant_config=scenario.plant, motion="kinematic", kp=1,
            kd=0, mirror_distance_m=d, demonstrator="twin",
            camera=scenario.camera, perspectives=[])
        builder.ExportInput(scene.desired_state["observer"], "q")
        diagram = builder.Build()
        context = diagram.CreateDefaultContext()
        plant, sg = scene.plant, scene.scene_graph
        lo = np.array([plant.GetJointByName(n, scene.instances["observer"])
                       .position_lower_limits()[0] for n in JOINT_NAMES])
        hi = np.array([plant.GetJointByName(n, scene.instances["observer"])
                       .position_upper_limits()[0] for n in JOINT_NAMES])
        rng = np.random.default_rng(7)
        reflect = np.diag([-1.0, 1.0, 1.0])
        S = np.diag([1.0, -1.0, 1.0])
        for _ in range(5):
            q = rng.uniform(lo, hi)
            diagram.get_input_port().FixValue(
                context, np.concatenate([q, np.zeros(NUM_JOINTS)]))
            query = sg.get_query_output_port().Eval(
                sg.GetMyContextFromRoot(context))
            inspector = query.inspector()
            ids = {inspector.GetName(g): g for g in
                   inspector.GetAllGeometryIds(Role.kIllustration)}
            checked = 0
            for name, g in ids.items():
                if not name.startswith("observer::"):
                    continue
                local = name.split("::", 1)[1]
                if local[:2] in ("l_", "r_"):
                    local = ("r_" if local[0] == "l" else "l_") + local[2:]
                X_obs = query.GetPoseInWorld(g)
                X_twin = query.GetPoseInWorld(ids[f"twin::{local}"])
                p = X_obs.translation()
                np.testing.assert_allclose(
                    X_twin.translation(), [2 * d - p[0], p[1], p[2]],
                    atol=1e-9, err_msg=name)
                np.testing.assert_allclose(
                    X_twin.rotation().matrix(),
                    reflect @ X_obs.rotation().matrix() @ S, atol=1e-9,
                    err_msg=name)
                checked += 1
            self.assertGreater(checked, 20)

    def test_the_twin_wears_mirrored_colours(self):
        scenario = Scenario()
        builder = DiagramBuilder()
        scene = AddMirrorScene(
            builder, plant_config=scenario.plant, motion="kinematic", kp=1,
            kd=0, mirror_distance_m=0.4, demonstrator="twin",
            camera=scenario.camera, perspectives=[])
        inspector = scene.scene_graph.model_inspector()

        def colour(name):
            (g,) = [g for g in inspector.GetAllGeometryIds(Role.kIllustration)
                    if inspector.GetName(g) == name]
            return inspector.GetIllustrationProperties(g).GetProperty(
                "phong", "diffuse").rgba

        np.testing.assert_array_equal(
            colour("twin::l_upper_arm_visual0"),
            colour("observer::r_upper_arm_visual0"))
        self.assertFalse(np.array_equal(
            colour("observer::l_upper_arm_visual0"),
            colour("observer::r_upper_arm_visual0")))


if __name__ == "__main__":
    unittest.main()
