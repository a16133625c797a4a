"""The simulated scene: cameras see the demonstrator, PD tracking, truth."""

import dataclasses
import pathlib
import unittest

import cv2
import numpy as np
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import LogVectorOutput

from mns_drake.diagram.build import BuildMnsDiagram
from mns_drake.pipeline.simulation import simulate
from mns_drake.robot.actions import (
    RAISE_LABELS,
    joint_segments,
    make_action,
    make_schedule,
)
from mns_drake.robot.cameras import (
    ForegroundShare,
    ImageRotation,
    SaltPepperNoise,
    foreground_share,
)
from mns_drake.robot.darwin_op import ARM_INDICES, NUM_JOINTS, mirror_matrix
from mns_drake.robot.scene import CHEST_HEIGHT_M, AddMirrorScene
from mns_drake.scenario import Perspective, Scenario, load_scenario

ARTIFACTS = pathlib.Path(__file__).resolve().parent / "artifacts"
HAND_TIP = np.array([0.130, 0.0, 0.0])


class TestCamerasSeeTheDemonstrator(unittest.TestCase):
    """Every camera of the default scenario sees the demonstrator in every
    Table 1 end pose: enough non-background pixels, and both hands inside
    the image."""

    @classmethod
    def setUpClass(cls):
        cls.scenario = load_scenario(["scenarios/default.yaml"])
        builder = DiagramBuilder()
        cls.scene = AddMirrorScene(
            builder, plant_config=cls.scenario.plant, motion="kinematic",
            kp=1, kd=0, mirror_distance_m=cls.scenario.robot.mirror_distance_m,
            demonstrator="twin", camera=cls.scenario.camera,
            perspectives=cls.scenario.perspectives)
        builder.ExportInput(cls.scene.desired_state["observer"], "q")
        cls.diagram = builder.Build()
        cls.context = cls.diagram.CreateDefaultContext()

    def render(self, q):
        self.diagram.get_input_port().FixValue(
            self.context, np.concatenate([q, np.zeros(NUM_JOINTS)]))
        return {view: np.array(port.Eval(port.get_system()
                                         .GetMyContextFromRoot(self.context))
                               .data[..., :3])
                for view, port in self.scene.cameras.items()}

    def plant_context(self, q):
        """A context of the (kinematic) plant with both robots posed."""
        plant, scene = self.scene.plant, self.scene
        context = plant.CreateDefaultContext()
        for name, q_robot in (("observer", q), ("twin", mirror_matrix() @ q)):
            plant.SetPositions(context, scene.instances[name],
                               scene.maps[name].P_q.T @ q_robot)
        return context

    def project(self, view, p_W, plant_context):
        """Pixel (u, v) of world point p_W in camera ``view``."""
        sensor = self.scene.cameras[view].get_system()
        camera = sensor.default_color_render_camera().core()
        plant = self.scene.plant
        if view == "v0":
            head = plant.GetBodyByName("head",
                                       self.scene.instances["observer"])
            X_WC = plant.EvalBodyPoseInWorld(plant_context, head) @ \
                sensor.default_X_PB()
        else:
            X_WC = sensor.default_X_PB()
        p_C = X_WC.inverse() @ p_W
        K = camera.intrinsics().intrinsic_matrix()
        uvw = K @ p_C
        return uvw[:2] / uvw[2], p_C[2]

    def test_every_view_sees_every_end_pose(self):
        ARTIFACTS.mkdir(exist_ok=True)
        c = self.scenario.camera
        background = np.round(255 * np.array(c.background.rgba[:3]))
        twin = self.scene.instances["twin"]
        plant = self.scene.plant
        for label in RAISE_LABELS:
            q = make_action(label).q_end
            images = self.render(q)
            plant_context = self.plant_context(q)
            for view, image in images.items():
                share = foreground_share(image, background)
                self.assertGreater(share, 0.03, f"{view} {label}")
                for side in ("l", "r"):
                    forearm = plant.GetBodyByName(f"{side}_forearm", twin)
                    p_W = plant.CalcPointsPositions(
                        plant_context, forearm.body_frame(), HAND_TIP,
                        plant.world_frame()).ravel()
                    if self.scenario.perspectives and view != "v0" and \
                            self._rotated(view):
                        continue
                    (u, v), depth = self.project(view, p_W, plant_context)
                    self.assertGreater(depth, 0, f"{view} {label}")
                    self.assertTrue(0 <= u < c.width and 0 <= v < c.height,
                                    f"{view} {label}: {side} hand at "
                                    f"({u:.0f}, {v:.0f})")
            if label == "BAR180":
                sheet = np.hstack(list(images.values()))
                cv2.imwrite(str(ARTIFACTS / "end_pose_BAR180.png"),
                            cv2.cvtColor(sheet, cv2.COLOR_RGB2BGR))

    def _rotated(self, view):
        return any(p.name == view and p.kind == "image_rotation"
                   for p in self.scenario.perspectives)

    def test_frames_change_when_the_twin_moves(self):
        # Both arms: from a side view a single arm can hide behind the torso.
        images_rest = self.render(make_action("BAR90").q_start)
        images_up = self.render(make_action("BAR90").q_end)
        for view in images_rest:
            changed = np.abs(images_rest[view].astype(int)
                             - images_up[view]).max(axis=-1) > 8
            self.assertGreater(changed.mean(), 0.002, view)


class TestImageRotation(unittest.TestCase):
    def test_rotating_by_180_degrees_flips_both_axes(self):
        rotation = ImageRotation(width=8, height=6, roll_deg=180,
                                 background_rgba=(0, 0, 0, 1))
        context = rotation.CreateDefaultContext()
        from pydrake.systems.sensors import ImageRgba8U
        image = ImageRgba8U(8, 6)
        rng = np.random.default_rng(0)
        image.mutable_data[:] = rng.integers(0, 255, (6, 8, 4), np.uint8)
        rotation.get_input_port().FixValue(context, image)
        out = rotation.get_output_port().Eval(context).data
        np.testing.assert_array_equal(out, image.data[::-1, ::-1])


class TestSaltPepperNoise(unittest.TestCase):
    def test_density_black_and_white_and_reproducible(self):
        from pydrake.systems.sensors import ImageRgba8U
        noise = SaltPepperNoise(width=320, height=240, density=0.2,
                                period=1 / 30, seed=[0, 3])
        context = noise.CreateDefaultContext()
        image = ImageRgba8U(320, 240)
        image.mutable_data[:] = 128
        noise.get_input_port().FixValue(context, image)
        out = noise.get_output_port().Eval(context).data.copy()
        changed = np.any(out[..., :3] != 128, axis=-1)
        self.assertAlmostEqual(changed.mean(), 0.2, delta=0.01)
        self.assertTrue(set(np.unique(out[changed][:, :3])) <= {0, 255})
        self.assertTrue(np.all(out[..., 3] == 128))
        again = noise.CreateDefaultContext()
        noise.get_input_port().FixValue(again, image)
        np.testing.assert_array_equal(
            noise.get_output_port().Eval(again).data, out)
        context.SetTime(1 / 30)
        self.assertFalse(np.array_equal(
            noise.get_output_port().Eval(context).data, out))
        with self.assertRaisesRegex(ValueError, "density"):
            SaltPepperNoise(width=8, height=6, density=1.0, period=1,
                            seed=0)


class TestPdTracking(unittest.TestCase):
    """A short babbling run of the PD plant: sensed joints track the
    command, the twin is the observer's mirror, and the joint-based truth
    agrees with the command."""

    @classmethod
    def setUpClass(cls):
        scenario = Scenario()
        scenario.perspectives = [Perspective(name="v1", azimuth_deg=90)]
        cls.scenario = scenario
        cls.schedule = make_schedule(
            labels=["RAR180", "RBAF90"], repetitions=1,
            duration_range_s=[1.0, 1.5], pause_range_s=[0.3, 0.6],
            fluid_probability=0.3, rng=np.random.default_rng(2))
        cls.mns = BuildMnsDiagram(scenario=scenario, schedule=cls.schedule)
        cls.context, _ = simulate(cls.mns, record=False)
        cls.t, cls.q = cls.mns.log(cls.context, "observer.q_sensed")
        _, cls.q_twin = cls.mns.log(cls.context, "twin.q_sensed")
        _, desired = cls.mns.log(cls.context, "motor_babbling.desired_state")
        cls.q_des = desired[:, :NUM_JOINTS]

    def test_sensed_angles_track_the_command(self):
        err = np.abs(self.q - self.q_des)
        # Tolerance: 0.05 rad at any frame, 0.02 rad RMS on the arms.
        self.assertLess(err.max(), 0.05)
        self.assertLess(np.sqrt((err[:, ARM_INDICES] ** 2).mean()), 0.02)

    def test_the_cameras_render_ahead_of_the_areas(self):
        # A diagram runs its systems' updates in the order they were
        # added: the scene, whose foreground share reads every camera,
        # first, then the brain with the areas.
        names = [system.get_name() for system in
                 self.mns.diagram.GetSystems()]
        self.assertLess(names.index("scene"), names.index("brain"))
        self.assertIs(self.mns.diagram.GetSubsystemByName("scene"),
                      self.mns.scene.diagram)
        scene = {system.get_name() for system in
                 self.mns.scene.diagram.GetSystems()}
        self.assertIn("foreground_share", scene)
        areas = {system.get_name() for system in
                 self.mns.brain.GetSystems()}
        self.assertLessEqual({"stsp_v0", "stsp_v1", "f5"}, areas)

    def test_twin_moves_the_mirrored_joints(self):
        np.testing.assert_allclose(self.q_twin, self.q @ mirror_matrix().T,
                                   atol=1e-3)

    def test_truth_from_sensed_angles_within_2_frames_of_the_command(self):
        g = self.scenario.ground_truth
        sensed = joint_segments(self.t, self.q, self.schedule,
                                speed_threshold=g.speed_threshold_rad_s)
        commanded = joint_segments(self.t, self.q_des, self.schedule,
                                   speed_threshold=g.speed_threshold_rad_s)
        self.assertEqual([s.label for s in sensed],
                         [p.label for p in self.schedule.primitives])
        self.assertEqual(len(sensed), len(commanded))
        for a, b in zip(sensed, commanded):
            self.assertLessEqual(abs(a.start - b.start), 2)
            self.assertLessEqual(abs(a.end - b.end), 2)


if __name__ == "__main__":
    unittest.main()


class TestRenderEngines(unittest.TestCase):
    """Drake's GL engine (the default, on a virtual display when there is
    none) and its VTK engine draw the same robot in the same place."""

    def render(self, renderer_class, q):
        scenario = load_scenario([])
        scenario.camera.renderer_class = renderer_class
        builder = DiagramBuilder()
        scene = AddMirrorScene(
            builder, plant_config=scenario.plant, motion="kinematic", kp=1,
            kd=0, mirror_distance_m=scenario.robot.mirror_distance_m,
            demonstrator="twin", camera=scenario.camera,
            perspectives=scenario.perspectives[:1])
        builder.ExportInput(scene.desired_state["observer"], "q")
        diagram = builder.Build()
        context = diagram.CreateDefaultContext()
        diagram.get_input_port().FixValue(
            context, np.concatenate([q, np.zeros(NUM_JOINTS)]))
        background = np.round(255 * np.array(
            scenario.camera.background.rgba[:3]))
        masks = {}
        for view, port in scene.cameras.items():
            rgb = np.array(port.Eval(port.get_system().GetMyContextFromRoot(
                context)).data[..., :3]).astype(int)
            masks[view] = (np.abs(rgb - background) > 8).any(axis=-1)
        return masks

    def test_both_engines_draw_the_same_silhouettes(self):
        q = make_action("BAR90").q_end
        gl = self.render("RenderEngineGl", q)
        vtk = self.render("RenderEngineVtk", q)
        for view in gl:
            self.assertGreater(gl[view].mean(), 0.03, view)
            overlap = ((gl[view] & vtk[view]).sum()
                       / (gl[view] | vtk[view]).sum())
            self.assertGreater(overlap, 0.9, view)

    def test_no_display_and_no_xvfb_is_one_clear_error(self):
        import os
        from unittest import mock

        from mns_drake.robot import rendering
        with mock.patch.dict(os.environ, {"DISPLAY": ""}), \
                mock.patch.object(rendering.shutil, "which", lambda _: None):
            with self.assertRaisesRegex(rendering.DisplayError,
                                        "camera.renderer_class.*Xvfb"):
                rendering.make_render_engine("RenderEngineGl", (0, 0, 0))
        with self.assertRaisesRegex(ValueError, "RenderEngineGl"):
            rendering.make_render_engine("RenderEngineOptix", (0, 0, 0))


class TestForegroundShare(unittest.TestCase):
    def test_measured_from_the_first_sample(self):
        """The share is in the state from t = 0 (a logger's first sample
        comes before the first periodic update) and is that of the image
        the camera renders."""
        scenario = load_scenario(["scenarios/quick.yaml"])
        c = scenario.camera
        builder = DiagramBuilder()
        scene = AddMirrorScene(
            builder, plant_config=scenario.plant, motion="kinematic", kp=1,
            kd=0, mirror_distance_m=scenario.robot.mirror_distance_m,
            demonstrator="twin", camera=c, perspectives=[])
        builder.ExportInput(scene.desired_state["observer"], "q")
        share = builder.AddSystem(ForegroundShare(
            ["v0"], width=c.width, height=c.height,
            background_rgba=c.background.rgba, period=1 / c.fps, stride=3))
        builder.Connect(scene.cameras["v0"], share.get_input_port(0))
        log = LogVectorOutput(share.get_output_port(), builder, 1 / c.fps)
        diagram = builder.Build()
        simulator = Simulator(diagram)
        context = simulator.get_mutable_context()
        diagram.get_input_port().FixValue(context, np.zeros(2 * NUM_JOINTS))
        simulator.AdvanceTo(0.2)
        values = log.FindLog(context).data()[0]
        camera = scene.cameras["v0"]
        image = camera.Eval(camera.get_system().GetMyContextFromRoot(
            context)).data
        expected = foreground_share(
            image[::8, ::8], np.round(255 * np.array(c.background.rgba[:3])))
        # Still robots: every sample, t = 0 included, is the same share.
        self.assertGreater(expected, 0.0)
        np.testing.assert_allclose(values, expected)


class TestMovingViewpoints(unittest.TestCase):
    """Viewpoint variety: beside a perspective camera, one whose pose is
    drawn anew every frame within the ranges, reproducibly from the seed."""

    @classmethod
    def setUpClass(cls):
        cls.scenario = load_scenario([])
        cls.variety = cls.scenario.viewpoint_variety
        cls.period = 1 / cls.scenario.camera.fps
        builder = DiagramBuilder()
        cls.perspective = cls.scenario.perspectives[0]
        cls.scene = AddMirrorScene(
            builder, plant_config=cls.scenario.plant, motion="kinematic",
            kp=1, kd=0, mirror_distance_m=cls.scenario.robot.mirror_distance_m,
            demonstrator="twin", camera=cls.scenario.camera,
            perspectives=[cls.perspective], moving=[cls.perspective.name],
            variety=cls.variety, seed=[7, 4, 0])
        builder.ExportInput(cls.scene.desired_state["observer"], "q")
        cls.diagram = builder.Build()
        cls.context = cls.diagram.CreateDefaultContext()
        cls.diagram.get_input_port().FixValue(
            cls.context, np.zeros(2 * NUM_JOINTS))

    def frame(self, k):
        self.context.SetTime(k * self.period)
        name = self.perspective.name
        return [np.array(port.Eval(port.get_system().GetMyContextFromRoot(
            self.context)).data[..., :3]).astype(int)
            for port in (self.scene.cameras[name],
                         self.scene.moving_cameras[name])]

    def test_the_moving_camera_moves_every_frame_and_the_view_stays(self):
        fixed0, moving0 = self.frame(0)
        fixed1, moving1 = self.frame(1)
        fixed2, moving2 = self.frame(2)
        # Frame 0 is the perspective itself.
        np.testing.assert_array_equal(moving0, fixed0)
        np.testing.assert_array_equal(fixed1, fixed0)
        np.testing.assert_array_equal(fixed2, fixed0)
        self.assertGreater(np.abs(moving1 - fixed0).mean(), 1.0)
        self.assertGreater(np.abs(moving2 - moving1).mean(), 1.0)
        # The same frame again: the same pose.
        np.testing.assert_array_equal(self.frame(1)[1], moving1)

    def test_poses_stay_within_the_ranges(self):
        viewpoints = self.diagram.GetSubsystemByName("moving_viewpoints")
        p, v = self.perspective, self.variety
        target = np.array([2 * self.scenario.robot.mirror_distance_m, 0,
                           CHEST_HEIGHT_M])
        azimuths, elevations = [], []
        for k in range(1, 200):
            offset = viewpoints.pose(0, k).translation() - target
            distance = np.linalg.norm(offset)
            self.assertAlmostEqual(distance, p.distance_m, places=6)
            elevations.append(np.degrees(np.arcsin(offset[2] / distance)))
            azimuths.append(np.degrees(np.arctan2(-offset[1], -offset[0])))
        for values, centre, half in ((azimuths, p.azimuth_deg, v.azimuth_deg),
                                     (elevations, p.elevation_deg,
                                      v.elevation_deg)):
            values = np.asarray(values) - centre
            self.assertLessEqual(np.abs(values).max(), half + 1e-6)
            # Drawn over the whole range, not one corner of it.
            self.assertGreater(values.max(), 0.8 * half)
            self.assertLess(values.min(), -0.8 * half)

    def test_the_detectors_frames_come_from_their_wider_sector(self):
        from pydrake.geometry import SceneGraph

        from mns_drake.learning.body_part_detector import FRAME_STRIDE
        from mns_drake.robot.cameras import MovingViewpoints
        wide = dataclasses.replace(self.variety, detector_azimuth_deg=35.0,
                                   detector_elevation_deg=25.0)
        viewpoints = MovingViewpoints(
            SceneGraph(), [self.perspective], target=[0.8, 0, 0.3],
            variety=wide, period=self.period, seed=[7, 4, 0],
            detector_stride=FRAME_STRIDE)
        for frame in range(1, 4 * FRAME_STRIDE):
            self.assertEqual(
                viewpoints.half_widths(frame),
                (35.0, 25.0) if frame % FRAME_STRIDE == 0 else
                (self.variety.azimuth_deg, self.variety.elevation_deg))
        # Off by default: every frame from the moving camera's ranges.
        self.assertEqual(self.variety.detector_azimuth_deg, 0.0)
        default = self.diagram.GetSubsystemByName("moving_viewpoints")
        self.assertEqual(default.half_widths(FRAME_STRIDE),
                         (self.variety.azimuth_deg,
                          self.variety.elevation_deg))

    def test_the_scene_draws_the_detectors_frames_at_its_frame_stride(self):
        variety = dataclasses.replace(self.variety, detector_frame_stride=4,
                                      detector_elevation_deg=25.0)
        builder = DiagramBuilder()
        AddMirrorScene(
            builder, plant_config=self.scenario.plant, motion="kinematic",
            kp=1, kd=0,
            mirror_distance_m=self.scenario.robot.mirror_distance_m,
            demonstrator="twin", camera=self.scenario.camera,
            perspectives=[self.perspective], moving=[self.perspective.name],
            variety=variety, seed=[7, 4, 0])
        viewpoints = builder.Build().GetSubsystemByName("moving_viewpoints")
        wide = (variety.azimuth_deg, 25.0)
        self.assertEqual([viewpoints.half_widths(k) == wide
                          for k in range(1, 9)],
                         [False, False, False, True] * 2)
