"""What each camera can see of each action (``perception.visibility``)."""

import unittest

from mns_drake.perception.visibility import measure_visibility
from mns_drake.robot.actions import LOWER_OF
from mns_drake.scenario import ImageRotation, Perspective, load_scenario


class VisibilityTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        scenario = load_scenario([])
        scenario.perspectives = [
            Perspective(name="side", azimuth_deg=90.0, elevation_deg=60.0),
            ImageRotation(name="rotated", roll_deg=30.0)]
        cls.visibility = measure_visibility(scenario)

    def test_the_far_arm_at_rest_is_hidden_from_the_side(self):
        # From the twin's right, above the shoulder, its left arm hangs
        # behind the torso: the raises of that arm start out of sight (the
        # observer's left-arm actions: the twin is its mirror image), and
        # their lowers end there.
        hidden = self.visibility.hidden_boundaries()
        raises = ["LAR180", "LAR90", "RLAF", "RLAF90"]
        self.assertEqual(hidden["side"]["start"], raises)
        self.assertEqual(hidden["side"]["end"],
                         sorted(LOWER_OF[r] for r in raises))
        # Both arms: the near one is in sight.
        self.assertGreater(self.visibility.limb_share["side"]["BAR90"][0],
                           0.2)
        self.assertEqual(hidden["v0"], {"start": [], "end": []})

    def test_the_limb_share_is_the_moving_limbs_pixels(self):
        # In the mirror the arm is in view all along its path (overhead it
        # passes behind the head), and a lower starts where its raise ends.
        share = self.visibility.limb_share["v0"]
        self.assertGreater(min(share["RAR180"]), 0.85)
        self.assertEqual(share["RAL180"], share["RAR180"][::-1])

    def test_a_rotated_image_has_motion_but_no_label_image(self):
        self.assertIn("rotated", self.visibility.motion)
        self.assertNotIn("rotated", self.visibility.limb_share)
        self.assertEqual(self.visibility.hidden_actions()["v0"], [])


if __name__ == "__main__":
    unittest.main()
