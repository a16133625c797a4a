"""What a report says when nothing was imitated or recognised: not
measured, never the best value (a mean of no errors is no error)."""

import unittest

from mns_drake.outputs.headline import headline_numbers
from mns_drake.outputs.report import _imitation, _noise_lines, _regeneration
from mns_drake.outputs.scoring.recall import imitation_summary
from mns_drake.outputs.scoring.truth import mean, mean_or_none


def _report(imitation: dict, early) -> dict:
    return {"recall": {"per_view": {}, "overall_pct": 0.0},
            "imitation": imitation, "noise": [],
            "early_recognition_fraction": early,
            "timing": {"wall_s": 1.0}}


class TestNothingMeasured(unittest.TestCase):
    def test_no_imitation_has_no_joint_rms(self):
        summary = imitation_summary([])
        self.assertIsNone(summary["joint_rmse_rad"])
        self.assertIsNone(summary["max_rmse_rad"])
        played = imitation_summary([{"rms_rad": 0.02}, {"rms_rad": 0.04}])
        self.assertAlmostEqual(played["joint_rmse_rad"], 0.03)
        self.assertEqual(played["max_rmse_rad"], 0.04)

    def test_the_headline_leaves_out_what_was_not_measured(self):
        rows = headline_numbers(_report(imitation_summary([]),
                                        mean_or_none([])))
        self.assertNotIn("imitation joint RMS (rad)", rows)
        self.assertNotIn("early recognition (share seen)", rows)
        rows = headline_numbers(_report(
            imitation_summary([{"rms_rad": 0.02}]), 0.4))
        self.assertEqual(rows["imitation joint RMS (rad)"][0], 0.02)
        self.assertEqual(rows["early recognition (share seen)"][0], 0.4)

    def test_the_markdown_says_nothing_was_played(self):
        lines = _noise_lines(_report(imitation_summary([]), None))
        self.assertIn("Imitation: no primitive played.", lines)
        self.assertIn("Early recognition: no primitive recognised.", lines)
        self.assertIn("joint RMS after DTW mean 0.0200",
                      _imitation(imitation_summary([{"rms_rad": 0.02}])))
        self.assertEqual(_regeneration({"mean": None}),
                         "no segment regenerated.")

    def test_an_empty_accuracy_stays_zero(self):
        # An accuracy of nothing found is the worst value, as reported.
        self.assertEqual(mean([]), 0.0)
        self.assertIsNone(mean_or_none([]))


if __name__ == "__main__":
    unittest.main()
