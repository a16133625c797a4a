"""Views never trained (tests/scenarios/view_invariance.yaml, body parts
from the label image), end to end:
with both levers (the defaults: body-centred framing, viewpoint variety
while babbling), with framing alone (tests/scenarios/no_variety.yaml), and
with neither (scenarios/ablation_view_specific.yaml); STSa's recall tests
with and without (scenarios/ablation_recall_tests.yaml, the both-levers
model recalled again); the open set; `mns-drake views` on the saved model.

Measured on this scenario (seed 1), of 8 primitives: both levers: every
trained view 8, 'between' (15 degrees from v1) 8, 'farther' (1.25x) 8,
'rolled' (10 degrees) 8, 'wider' (25 degrees) 6 (7 before the path test
for a view in another direction), 'outside' 0, no wrong answer; without
the recall tests 'wider' 4 with view-tolerant features on frames, 6 on
body parts (the default); framing alone: 'between' 0,
'farther' 7, 'rolled' 8; neither: 0 on each view never trained, every
failure explicit (in both, v2 7 of 8: the trained camera's stricter tests
without view-tolerant classes behind them). Every primitive never babbled
failed, but on 'wider' with the recall tests (2 of 4: its looser tests
are the open set's cost).
"""

import json
import pathlib
import shutil
import subprocess
import sys
import unittest

ROOT = pathlib.Path(__file__).resolve().parents[1]
SCENARIO = ROOT / "tests" / "scenarios" / "view_invariance.yaml"
NO_VARIETY = ROOT / "tests" / "scenarios" / "no_variety.yaml"
ARTIFACTS = ROOT / "tests" / "artifacts"
BOTH = ARTIFACTS / "view_invariance"
FRAMED = ARTIFACTS / "view_invariance_framing"
ABLATION = ARTIFACTS / "view_invariance_ablation"
VIEWS = ARTIFACTS / "view_tuning"
UNTESTED = ARTIFACTS / "view_invariance_no_recall_tests"


def cli(*args):
    return [sys.executable, "-m", "mns_drake.cli", *map(str, args)]


class TestViewInvariance(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        for folder in (BOTH, FRAMED, ABLATION, VIEWS, UNTESTED):
            shutil.rmtree(folder, ignore_errors=True)
        runs = {out: (SCENARIO, *extra) for out, extra in (
            (BOTH, ()), (FRAMED, (NO_VARIETY,)),
            (ABLATION, (ROOT / "scenarios/ablation_view_specific.yaml",)))}
        cls.returncodes, cls.errors, cls.reports = {}, {}, {}
        # Two at a time, one a core: the two runs, then the third beside
        # the both-levers model recalled with the recall tests as before.
        recall = cli("recall", "--model", BOTH / "model.npz",
                     ROOT / "scenarios/ablation_recall_tests.yaml", "--out",
                     UNTESTED, "--workers", "1", "--quiet")
        names = list(runs)
        for batch in (names[:2], names[2:] + [UNTESTED]):
            started = {out: subprocess.Popen(
                recall if out == UNTESTED else
                cli("run", *runs[out], "--out", out, "--quiet"), cwd=ROOT,
                stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
                for out in batch}
            for out, run in started.items():
                _, cls.errors[out] = run.communicate(timeout=900)
                cls.returncodes[out] = run.returncode
                report = out / "report.json"
                cls.reports[out] = json.loads(report.read_text()) \
                    if report.exists() else None
        cls.untested = (cls.returncodes.pop(UNTESTED),
                        cls.errors.pop(UNTESTED), cls.reports.pop(UNTESTED))

    def per_view(self, out):
        return self.reports[out]["recall"]["per_view"]

    def test_every_run_completes(self):
        self.assertEqual(set(self.returncodes.values()), {0}, self.errors)

    def test_both_levers_recall_views_never_trained(self):
        rows = self.per_view(BOTH)
        for view in ("v0", "v1", "v2"):
            self.assertEqual(rows[view]["correct"], rows[view]["trials"],
                             (view, rows[view]))
        for view in ("between", "farther", "rolled"):
            self.assertFalse(rows[view]["trained"])
            self.assertEqual(rows[view]["seen_through"], "v1")
            self.assertGreaterEqual(rows[view]["correct"], 7,
                                    (view, rows[view]))
            self.assertEqual(rows[view]["wrong"], 0, (view, rows[view]))
        # Outside every sector: not recognised, and not mistaken.
        self.assertEqual(rows["outside"]["wrong"], 0, rows["outside"])

    def test_recall_tests_keep_a_view_25_degrees_away(self):
        returncode, stderr, untested = self.untested
        self.assertEqual(returncode, 0, stderr)
        rows, before = self.per_view(BOTH), untested["recall"]["per_view"]
        self.assertGreaterEqual(rows["wider"]["correct"], 6, rows["wider"])
        self.assertEqual(rows["wider"]["wrong"], 0, rows["wider"])
        # With view-tolerant features on body parts the end tests at the
        # memory's vigilance reach it too (6 of 8, measured; on frames
        # they failed it, 4 of 8, and the recall tests took it to 6).
        self.assertGreaterEqual(before["wider"]["correct"], 6,
                                before["wider"])
        # The trained views and the framed ones as before.
        for view in ("v0", "v1", "v2", "between", "farther", "rolled"):
            self.assertEqual(before[view]["correct"], rows[view]["correct"],
                             view)

    def trained_views_recall(self, rows):
        # Without viewpoint variety no view-tolerant classes back a
        # trained camera's stricter recall tests: v2 fails one of 8 here
        # (measured, framing alone and neither lever), never a wrong one.
        for view in ("v0", "v1", "v2"):
            self.assertGreaterEqual(rows[view]["correct"],
                                    rows[view]["trials"] - 1, view)
            self.assertEqual(rows[view]["wrong"], 0, view)

    def test_framing_alone_recalls_farther_and_rolled_views(self):
        rows = self.per_view(FRAMED)
        self.trained_views_recall(rows)
        for view, least in (("farther", 6), ("rolled", 7)):
            self.assertGreaterEqual(rows[view]["correct"], least,
                                    (view, rows[view]))
            self.assertEqual(rows[view]["wrong"], 0, (view, rows[view]))
        # The view between needs viewpoint variety.
        self.assertEqual(rows["between"]["correct"], 0, rows["between"])

    def test_without_the_levers_views_never_trained_fail(self):
        rows = self.per_view(ABLATION)
        for view in ("between", "farther", "rolled"):
            self.assertEqual(rows[view]["correct"], 0, (view, rows[view]))
            self.assertEqual(rows[view]["wrong"], 0, (view, rows[view]))
        self.trained_views_recall(rows)

    def test_primitives_never_babbled_fail_explicitly(self):
        # The partner performs two pairs the observer never babbled.
        for out, report in self.reports.items():
            for view, row in self.per_view(out).items():
                self.assertEqual(row["unknown_trials"], 4, (out, view))
                # A view in another direction is tested more loosely.
                self.assertGreaterEqual(row["unknown_rejected_pct"],
                                        50.0 if view == "wider" else 75.0,
                                        (out, view, row))
                # Known primitives are counted apart.
                self.assertEqual(row["trials"], 8, (out, view))
            self.assertGreaterEqual(
                report["recall"]["open_set"]["rejected_pct"], 90.0, out)

    def test_views_command_draws_the_tuning_curve(self):
        result = subprocess.run(
            cli("views", "--model", BOTH / "model.npz", "--out", VIEWS,
                "--step", "45", "--quiet"),
            cwd=ROOT, capture_output=True, text=True, timeout=900)
        self.assertEqual(result.returncode, 0, result.stderr)
        tuning = json.loads((VIEWS / "view_tuning.json").read_text())
        self.assertTrue((VIEWS / "figures" / "view_tuning.png").exists())
        self.assertIn("| azimuth (deg) |",
                      (VIEWS / "view_tuning.md").read_text())
        ring = tuning["sweeps"]["azimuth"]
        self.assertEqual([r["value"] for r in ring],
                         [45.0 * k for k in range(8)])
        by_azimuth = {r["value"]: r for r in ring}
        # The trained cameras are themselves, and recall all.
        for azimuth, view in ((45.0, "v1"), (180.0, "v2")):
            self.assertEqual(by_azimuth[azimuth]["view"], view)
            self.assertTrue(by_azimuth[azimuth]["trained"])
            self.assertEqual(by_azimuth[azimuth]["recall_pct"], 100.0)
        # The same model and cameras as the run: the same outcomes.
        self.assertEqual(by_azimuth[45.0]["correct"],
                         self.per_view(BOTH)["v1"]["correct"])
        for r in ring + tuning["sweeps"]["distance"]:
            self.assertEqual(r["correct"] + r["wrong"] + r["failed"],
                             r["trials"])
        # 90 degrees from both trained cameras: outside every sector.
        self.assertLess(by_azimuth[270.0]["recall_pct"], 50.0)
        widths = tuning["half_max_width_deg"]
        self.assertEqual(set(widths), {"v1", "v2"})
        self.assertAlmostEqual(tuning["mean_half_max_width_deg"],
                               (widths["v1"] + widths["v2"]) / 2)
        self.assertGreater(widths["v1"], 0)
        self.assertLess(widths["v1"], 360)
        distance = {round(r["value"], 2): r
                    for r in tuning["sweeps"]["distance"]}
        self.assertGreaterEqual(distance[1.3]["recall_pct"], 75.0)
        roll = {r["value"]: r for r in tuning["sweeps"]["roll"]}
        self.assertGreaterEqual(roll[10.0]["recall_pct"], 75.0)

    def test_views_in_shards_equal_one_process(self):
        # The curve above (its batches over the default two workers) and
        # the same in one process, one batch.
        if not (VIEWS / "view_tuning.json").exists():
            self.test_views_command_draws_the_tuning_curve()
        one = ARTIFACTS / "view_tuning_one_process"
        shutil.rmtree(one, ignore_errors=True)
        run = subprocess.run(
            cli("views", "--model", BOTH / "model.npz", "--out", one,
                "--step", "45", "--batch", "100", "--workers", "1",
                "--quiet"),
            cwd=ROOT, capture_output=True, text=True, timeout=900)
        self.assertEqual(run.returncode, 0, run.stderr)
        results = [json.loads((out / "view_tuning.json").read_text())
                   for out in (VIEWS, one)]
        for r in results:
            del r["wall_s"]
        self.assertEqual(results[0], results[1])

    def test_a_bad_views_request_is_refused(self):
        for args, message in ((("--step", "7"), "--step 7 must divide"),
                              (("--around", "v9"), "not a trained camera"),
                              (("--workers", "0"), "--workers 0 must be")):
            result = subprocess.run(
                cli("views", "--model", BOTH / "model.npz", "--out",
                    ARTIFACTS / "views_refused", *args, "--quiet"),
                cwd=ROOT, capture_output=True, text=True, timeout=300)
            self.assertEqual(result.returncode, 2, result.stderr)
            self.assertIn(message, result.stderr)
            self.assertEqual(result.stderr.count("\n"), 1, result.stderr)


if __name__ == "__main__":
    unittest.main()
