"""The DARwIn-OP model: joints, masses, inertias, height, actuators."""

import importlib.util
import unittest

import numpy as np
from pydrake.geometry import Box, Capsule, Role
from pydrake.math import RigidTransform
from pydrake.multibody.plant import AddMultibodyPlantSceneGraph
from pydrake.multibody.tree import RevoluteJoint
from pydrake.systems.framework import DiagramBuilder

from mns_drake.robot.darwin_op import JOINT_NAMES, URDF_PATH, rest_pose
from mns_drake.robot.scene import TORSO_HEIGHT_M, AddDarwinOp


def make_plant():
    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlantSceneGraph(builder, 0.001)
    instance = AddDarwinOp(plant, name="robot",
                           X_WT=RigidTransform([0, 0, TORSO_HEIGHT_M]))
    plant.Finalize()
    diagram = builder.Build()
    return diagram, plant, scene_graph, instance


class TestUrdf(unittest.TestCase):
    def test_checked_in_urdf_is_what_the_generator_writes(self):
        spec = importlib.util.spec_from_file_location(
            "make_darwin_op_urdf",
            URDF_PATH.with_name("make_darwin_op_urdf.py"))
        module = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(module)
        self.assertEqual(URDF_PATH.read_text(), module.make_urdf(),
                         "run python models/make_darwin_op_urdf.py")

    def test_twenty_revolute_joints_named_as_in_the_sheet(self):
        _, plant, _, instance = make_plant()
        revolute = [plant.get_joint(j) for j in plant.GetJointIndices(instance)
                    if isinstance(plant.get_joint(j), RevoluteJoint)]
        self.assertEqual(sorted(j.name() for j in revolute),
                         sorted(JOINT_NAMES))
        self.assertEqual(plant.num_positions(instance), 20)

    def test_every_joint_has_an_actuator_with_the_mx28_limits(self):
        _, plant, _, instance = make_plant()
        actuated = {}
        for a in plant.GetJointActuatorIndices(instance):
            actuator = plant.get_joint_actuator(a)
            actuated[actuator.joint().name()] = actuator.effort_limit()
        self.assertEqual(set(actuated), set(JOINT_NAMES))
        self.assertTrue(all(v == 2.5 for v in actuated.values()))
        for name in JOINT_NAMES:
            joint = plant.GetJointByName(name, instance)
            self.assertLess(joint.position_lower_limits()[0],
                            joint.position_upper_limits()[0])
            self.assertAlmostEqual(joint.velocity_upper_limits()[0], 5.7)

    def test_total_mass(self):
        _, plant, _, instance = make_plant()
        mass = sum(plant.get_body(b).default_mass()
                   for b in plant.GetBodyIndices(instance))
        self.assertGreaterEqual(mass, 2.7)
        self.assertLessEqual(mass, 3.1)

    def test_inertias_are_physical_and_of_the_right_scale(self):
        _, plant, _, instance = make_plant()
        for b in plant.GetBodyIndices(instance):
            body = plant.get_body(b)
            m = body.default_mass()
            if m == 0:
                continue
            I = body.default_rotational_inertia().CopyToFullMatrix3()
            eig = np.linalg.eigvalsh(I)
            self.assertTrue(np.all(eig > 0), body.name())
            # Triangle inequality of principal moments.
            self.assertLessEqual(eig[2], eig[0] + eig[1] + 1e-12, body.name())
            # A link of these sizes (< 0.12 m) has m r^2 / 10 < I < m r^2.
            self.assertLess(eig[2], m * 0.12**2, body.name())
            self.assertGreater(eig[2], m * 0.01**2 / 10, body.name())

    def test_standing_height_and_feet_on_the_floor(self):
        diagram, plant, scene_graph, instance = make_plant()
        context = diagram.CreateDefaultContext()
        plant_context = plant.GetMyMutableContextFromRoot(context)
        q = rest_pose(head_tilt=np.pi / 4)  # head level
        for name, value in zip(JOINT_NAMES, q):
            plant.GetJointByName(name, instance).set_angle(plant_context,
                                                           value)
        query = scene_graph.get_query_output_port().Eval(
            scene_graph.GetMyContextFromRoot(context))
        inspector = query.inspector()
        top, bottom = -np.inf, np.inf
        for g in inspector.GetAllGeometryIds(Role.kIllustration):
            X = query.GetPoseInWorld(g)
            shape = inspector.GetShape(g)
            if isinstance(shape, Box):
                half = np.array([shape.width(), shape.depth(),
                                 shape.height()]) / 2
                corners = np.array([[sx, sy, sz] for sx in (-1, 1)
                                    for sy in (-1, 1) for sz in (-1, 1)])
                z = (X.rotation().matrix() @ (corners * half).T).T[:, 2] + \
                    X.translation()[2]
                top, bottom = max(top, z.max()), min(bottom, z.min())
            elif isinstance(shape, Capsule):
                axis = X.rotation().matrix()[:, 2]
                reach = abs(axis[2]) * shape.length() / 2 + shape.radius()
                top = max(top, X.translation()[2] + reach)
        self.assertGreaterEqual(top, 0.43)
        self.assertLessEqual(top, 0.48)
        self.assertAlmostEqual(bottom, 0.0, delta=0.005)


if __name__ == "__main__":
    unittest.main()
