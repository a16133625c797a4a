"""The wiring rules of build.py that need no simulation."""

import unittest

from mns_drake.build import feature_views
from mns_drake.scenario import ImageRotation, Perspective, Recall, Scenario


class TestFeatureViews(unittest.TestCase):
    def test_an_untrained_view_is_seen_through_the_nearest_trained(self):
        s = Scenario(perspectives=[
            Perspective(name="v1", azimuth_deg=45.0),
            Perspective(name="v2", azimuth_deg=180.0),
            Perspective(name="u1", azimuth_deg=60.0, trained=False),
            Perspective(name="u2", azimuth_deg=-160.0, trained=False),
            Perspective(name="u3", azimuth_deg=10.0, elevation_deg=0.0,
                        trained=False),
            ImageRotation(name="r1", roll_deg=90.0),
            ImageRotation(name="r2", roll_deg=80.0, trained=False)])
        self.assertEqual(feature_views(s), {
            "v0": "v0", "v1": "v1", "v2": "v2", "u1": "v1", "u2": "v2",
            "u3": "v0", "r1": "r1", "r2": "r1"})

    def test_noise_streams(self):
        s = Scenario(recall=Recall(salt_pepper=[0.0, 0.25],
                                   denoise_median=5))
        self.assertEqual(s.noise_streams(), {
            "v0_sp00_median5": (0.0, 5), "v0_sp25": (0.25, 0),
            "v0_sp25_median5": (0.25, 5)})


if __name__ == "__main__":
    unittest.main()
