"""A partner who is not the observer's twin: colours, size, its own URDF."""

import pathlib
import tempfile
import unittest
import xml.etree.ElementTree as ET

import numpy as np
from pydrake.systems.framework import DiagramBuilder

from mns_drake.areas.stsp import grey_frame
from mns_drake.perception.framing import frame_warp, measure_framing
from mns_drake.robot.appearance import dressed
from mns_drake.robot.darwin_op import NUM_JOINTS, URDF_PATH, rest_pose
from mns_drake.robot.scene import AddMirrorScene
from mns_drake.scenario import ScenarioError, load_scenario
from mns_drake.scenario.schema import Partner

GREY = [0.15, 0.15, 0.18, 1.0]


def links(text):
    return {link.get("name"): link for link in ET.fromstring(text)
            .iter("link")}


def render_partner(partner, view="v1"):
    """(colour, depth) of the partner at rest seen by ``view``."""
    scenario = load_scenario([])
    builder = DiagramBuilder()
    scene = AddMirrorScene(
        builder, plant_config=scenario.plant, motion="kinematic", kp=1.0,
        kd=0.0, mirror_distance_m=0.4, demonstrator="partner",
        camera=scenario.camera, partner=partner,
        perspectives=[p for p in scenario.perspectives if p.name == view])
    for name in ("observer", "partner"):
        builder.ExportInput(scene.desired_state[name])
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    for i in range(2):
        diagram.get_input_port(i).FixValue(context, np.concatenate(
            [rest_pose(0.66), np.zeros(NUM_JOINTS)]))

    def render(port):
        return np.array(port.Eval(port.get_system().GetMyContextFromRoot(
            context)).data)

    return render(scene.cameras[view]), render(scene.depth_images[view])


class TestDressed(unittest.TestCase):
    text = pathlib.Path(URDF_PATH).read_text()

    def test_colours_by_pattern(self):
        out = links(dressed(self.text, colours={"*_upper_arm": GREY}))
        for name in ("l_upper_arm", "r_upper_arm"):
            self.assertEqual({c.get("rgba") for c in out[name].iter("color")},
                             {"0.15 0.15 0.18 1"})
        before = links(self.text)
        self.assertEqual(
            [c.get("rgba") for c in out["l_forearm"].iter("color")],
            [c.get("rgba") for c in before["l_forearm"].iter("color")])

    def test_scale(self):
        out, before = links(dressed(self.text, scale=1.1)), links(self.text)
        size = lambda l: [float(v) for v in l.find("visual/geometry/box")  # noqa: E731
                          .get("size").split()]
        np.testing.assert_allclose(size(out["torso"]),
                                   1.1 * np.array(size(before["torso"])))
        mass = lambda l: float(l.find("inertial/mass").get("value"))  # noqa: E731
        self.assertAlmostEqual(mass(out["torso"]),
                               1.1 ** 3 * mass(before["torso"]), places=6)
        joint = {j.get("name"): j for j in ET.fromstring(
            dressed(self.text, scale=1.1)).iter("joint")
            if j.get("type")}["head_pan"]
        np.testing.assert_allclose(
            [float(v) for v in joint.find("origin").get("xyz").split()],
            [0, 0, 1.1 * 0.051])

    def test_unchanged_is_the_text_itself(self):
        self.assertIs(dressed(self.text), self.text)


class TestRenderedPartner(unittest.TestCase):
    def test_other_colours_change_the_image_not_the_depth(self):
        rgb, depth = render_partner(Partner())
        grey_rgb, grey_depth = render_partner(Partner(colours={
            "*_upper_arm": GREY, "*_forearm": GREY, "*_shoulder": GREY}))
        self.assertGreater(np.mean(np.any(rgb != grey_rgb, axis=-1)), 0.005)
        np.testing.assert_array_equal(depth, grey_depth)

    def test_a_larger_partner_fills_more_of_the_image(self):
        sizes = [np.isfinite(render_partner(Partner(scale=s))[1]).sum()
                 for s in (0.9, 1.0, 1.1)]
        self.assertLess(sizes[0], sizes[1])
        self.assertLess(sizes[1], sizes[2])
        self.assertAlmostEqual(sizes[2] / sizes[1], 1.21, delta=0.1)


class TestFraming(unittest.TestCase):
    def test_a_partner_of_another_size_is_zoomed_back(self):
        # Scaled about its torso, a partner looks as a camera nearer or
        # farther shows the twin: every trained camera's STSp zooms its
        # frames back (perception/framing.py), the head camera too.
        scenario = load_scenario([])
        for view in ("v0", "v2", "v5"):
            twin = measure_framing(grey_frame(
                render_partner(Partner(), view)[0], scenario.stsp))
            for scale in (0.9, 1.1):
                seen = measure_framing(grey_frame(render_partner(
                    Partner(scale=scale), view)[0], scenario.stsp))
                warp = frame_warp(seen, twin, (240, 320))
                self.assertIsNotNone(warp, (view, scale))
                zoom = np.hypot(*warp[:, 0])
                self.assertAlmostEqual(zoom, 1 / scale, delta=0.02)


class TestValidation(unittest.TestCase):
    def check(self, text, pattern):
        with self.assertRaisesRegex(ScenarioError, pattern):
            load_scenario(overrides=text)

    def test_bad_values_are_named(self):
        self.check("{recall: {partner: {scale: 3.0}}}",
                   r"recall\.partner\.scale.*\[0\.5, 2\]")
        self.check("{recall: {partner: {colours: {torso: [1, 0, 0]}}}}",
                   r"recall\.partner\.colours\.torso.*\[r, g, b, a\]")
        self.check("{recall: {partner: {colours: {torso: [1, 0, 0, 2]}}}}",
                   r"recall\.partner\.colours\.torso")
        self.check("{recall: {partner: {colours: {tail: [1, 0, 0, 1]}}}}",
                   r"recall\.partner\.colours\.tail.*link name or glob")
        self.check("{recall: {partner: {urdf: /nonexistent.urdf}}}",
                   r"recall\.partner\.urdf.*does not exist")

    def test_a_urdf_without_the_body_parts_is_refused(self):
        text = pathlib.Path(URDF_PATH).read_text().replace(
            'name="l_forearm"', 'name="l_lower_arm"').replace(
            "<child link=\"l_forearm\"/>", "<child link=\"l_lower_arm\"/>")
        with tempfile.TemporaryDirectory() as tmp:
            path = pathlib.Path(tmp) / "other.urdf"
            path.write_text(text)
            self.check(f"{{recall: {{partner: {{urdf: {path}}}}}}}",
                       r"recall\.partner\.urdf.*l_forearm")

    def test_good_values_load(self):
        s = load_scenario(overrides="{recall: {partner: {scale: 0.9, "
                          "colours: {'*_forearm': [0.15, 0.15, 0.18, 1]}}}}")
        self.assertEqual(s.recall.partner.scale, 0.9)


if __name__ == "__main__":
    unittest.main()
