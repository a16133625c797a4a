"""The view-tuning curve's parts (mns_drake/pipeline/view_tuning.py),
without simulating."""

import unittest

from mns_drake.pipeline.view_tuning import (
    angle_between,
    half_max_width,
    tuning_views,
)
from mns_drake.scenario import Perspective, Scenario


class TestHalfMaxWidth(unittest.TestCase):
    ring = [7.5 * k for k in range(48)]

    def test_a_tuning_curve_falling_off_both_ways(self):
        # 100 % at 45 degrees, falling 10 points per 7.5 degrees: half
        # (50 %) is reached 37.5 degrees each way.
        recall = [max(0.0, 100 - 10 * abs((a - 45 + 180) % 360 - 180) / 7.5)
                  for a in self.ring]
        self.assertAlmostEqual(half_max_width(self.ring, recall, 45.0), 75.0)

    def test_crossings_are_interpolated(self):
        recall = [0.0] * 48
        recall[6], recall[5], recall[7] = 100.0, 75.0, 25.0
        # Left: from 75 to 0 crosses 50 a third of the step on; right:
        # from 100 to 25, two thirds.
        self.assertAlmostEqual(half_max_width(self.ring, recall, 45.0),
                               7.5 * (1 + 1 / 3) + 7.5 * 2 / 3)

    def test_flat_and_empty_curves(self):
        self.assertEqual(half_max_width(self.ring, [90.0] * 48, 45.0), 360.0)
        self.assertEqual(half_max_width(self.ring, [0.0] * 48, 45.0), 0.0)

    def test_an_uneven_ring(self):
        # 100 at 45, 0 at 0 and 90: half is reached 22.5 degrees each way.
        self.assertAlmostEqual(half_max_width([0, 90, 45, 180, 270],
                                              [0, 0, 100, 0, 0], 45.0),
                               45.0)
        # 100 at 45 and 90, 0 at 0 and 180: 22.5 + 45 + 45.
        self.assertAlmostEqual(half_max_width([0, 45, 90, 180, 270],
                                              [0, 100, 100, 0, 0], 45.0),
                               112.5)

    def test_a_span_is_its_own_channels(self):
        # 100 % from 45 to 135 degrees, read through v1 up to 90 and
        # through v3 from 97.5: each camera's span ends half way between
        # 90 and 97.5, not at the other's far side.
        recall = [100.0 if 45 <= a <= 135 else 0.0 for a in self.ring]
        channel = ["v1" if a <= 90 else "v3" for a in self.ring]
        self.assertAlmostEqual(half_max_width(self.ring, recall, 45.0),
                               90.0 + 7.5)
        # Left of 45: from 100 to 0 over 7.5 degrees, half way.
        self.assertAlmostEqual(
            half_max_width(self.ring, recall, 45.0, channel),
            3.75 + 45.0 + 3.75)
        self.assertAlmostEqual(
            half_max_width(self.ring, recall, 135.0, channel),
            3.75 + 37.5 + 3.75)
        # Falling below half before the half way: where it falls.
        recall = [100.0 if 45 <= a <= 82.5 else 60.0 if a == 90 else 0.0
                  for a in self.ring]
        self.assertAlmostEqual(
            half_max_width(self.ring, recall, 45.0, channel),
            3.75 + 45.0 + 7.5 * 10 / 60)

    def test_the_ring_wraps_around(self):
        recall = [100.0 if abs((a + 180) % 360 - 180) <= 7.5 else 0.0
                  for a in self.ring]
        self.assertAlmostEqual(half_max_width(self.ring, recall, 0.0), 22.5)


class TestTuningViews(unittest.TestCase):
    def test_the_ring_and_the_sweeps(self):
        scenario = Scenario()
        views, centre, ring_el = tuning_views(scenario, step_deg=7.5)
        self.assertEqual(centre.name, "v1")
        self.assertEqual(ring_el, 10.0)
        sweeps = {}
        for sweep, value, p in views:
            sweeps.setdefault(sweep, []).append((value, p))
            self.assertFalse(p.trained)
        self.assertEqual(len(sweeps["azimuth"]), 48)
        coarse = [v for sweep, v, _ in tuning_views(scenario,
                                                    step_deg=90.0)[0]
                  if sweep == "azimuth"]
        # Through the trained cameras at the ring's elevation.
        self.assertEqual(coarse, [0.0, 45.0, 90.0, 135.0, 180.0, 270.0,
                                  315.0])
        self.assertTrue(all(p.elevation_deg == 10.0
                            for _, p in sweeps["azimuth"]))
        # Elevation, distance and roll change one thing about v1 each.
        for value, p in sweeps["elevation"]:
            self.assertEqual((p.azimuth_deg, p.elevation_deg), (45.0, value))
        self.assertEqual(min(v for v, _ in sweeps["elevation"]), -20.0)
        self.assertEqual(max(v for v, _ in sweeps["elevation"]), 40.0)
        self.assertEqual([round(p.distance_m, 3)
                          for _, p in sweeps["distance"]],
                         [0.48, 0.6, 0.72, 0.88, 1.04, 1.2])
        self.assertEqual(sorted(v for v, _ in sweeps["roll"]),
                         [-20, -15, -10, -5, 5, 10, 15, 20])
        names = [p.name for _, _, p in views]
        self.assertEqual(len(set(names)), len(names))

    def test_around_must_be_a_trained_camera(self):
        with self.assertRaisesRegex(ValueError, "v7.*not a trained"):
            tuning_views(Scenario(), around="v7")

    def test_angle_between_views(self):
        a = Perspective(azimuth_deg=45.0, elevation_deg=10.0)
        self.assertAlmostEqual(angle_between(a, a), 0.0, places=5)
        self.assertAlmostEqual(angle_between(
            Perspective(azimuth_deg=0.0, elevation_deg=0.0),
            Perspective(azimuth_deg=90.0, elevation_deg=0.0)), 90.0)


if __name__ == "__main__":
    unittest.main()
