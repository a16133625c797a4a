"""Sweeps and tuning on a real Dask LocalCluster (2 worker processes), on
the tiny scenario (tests/sweeps/tiny.yaml, about 10 s a run)."""

import contextlib
import json
import math
import os
import pathlib
import shutil
import signal
import subprocess
import sys
import tempfile
import threading
import time
import unittest

import numpy as np
from scipy import stats

from mns_drake.distributed.cluster import worker_pids
from mns_drake.outputs.compare import compare_runs
from mns_drake.scenario import ScenarioError, load_scenario
from mns_drake.sweeps.schema import load_sweep, load_tune
from mns_drake.sweeps.sweep import run_sweep
from mns_drake.sweeps.tune import run_tune

ROOT = pathlib.Path(__file__).resolve().parents[1]
SWEEP = """
scenarios: [tests/sweeps/tiny.yaml]
set: "{recall: {salt_pepper: [0.0]}}"
variants:
  - {name: full}
  - {name: pca, overlays: [scenarios/ablation_pca.yaml]}
  - {name: bad, overlays: [scenarios/no_such_ablation.yaml]}
seeds: [0, 1]
"""


def cli(*args):
    return subprocess.run([sys.executable, "-m", "mns_drake.cli", *args],
                          cwd=ROOT, capture_output=True, text=True,
                          timeout=300)


class TestSweep(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.dir = pathlib.Path(tempfile.mkdtemp())
        (cls.dir / "sweep.yaml").write_text(SWEEP)
        cls.sweep = load_sweep(cls.dir / "sweep.yaml")
        cls.out = cls.dir / "out"
        with contextlib.chdir(ROOT):
            cls.body = run_sweep(cls.sweep, cls.out, workers=2)

    @classmethod
    def tearDownClass(cls):
        shutil.rmtree(cls.dir, ignore_errors=True)

    def reports(self, variant):
        return [json.loads((self.out / "runs" / variant / f"seed_{s}"
                            / "report.json").read_text()) for s in (0, 1)]

    def test_the_aggregate_is_the_per_run_reports_over_seeds(self):
        self.assertEqual(self.body["counts"], {"runs": 6, "ran": 4,
                                               "skipped": 0, "failed": 2})
        written = json.loads((self.out / "sweep.json").read_text())
        for variant in ("full", "pca"):
            reports = self.reports(variant)
            self.assertEqual([r["seed"] for r in reports], [0, 1])
            numbers = written["variants"][variant]["numbers"]
            for row, value in (
                    ("recall %, trained views",
                     lambda r: r["recall"]["overall_pct"]),
                    ("segmentation F1, v1", lambda r: r["segmentation"]
                     ["per_view"]["v1"]["boundary_f1"]),
                    ("F5 class purity %",
                     lambda r: 100 * r["f5"]["class_purity"])):
                x = np.array([value(r) for r in reports])
                s = numbers[row]
                self.assertEqual(s["n"], 2)
                self.assertAlmostEqual(s["mean"], x.mean())
                self.assertAlmostEqual(s["std"], x.std(ddof=1))
                self.assertAlmostEqual(s["ci95"], stats.t.ppf(0.975, 1)
                                       * x.std(ddof=1) / math.sqrt(2))
            # A run that measured nothing (imitated nothing) adds nothing
            # to a number, rather than a mean of nothing.
            imitated = [x for x in (r["imitation"]["joint_rmse_rad"]
                                    for r in reports) if x is not None]
            row = numbers.get("imitation joint RMS (rad)")
            self.assertEqual(row["n"] if row else 0, len(imitated))
            if imitated:
                self.assertAlmostEqual(row["mean"], np.mean(imitated))
        # The two variants differ in what they ran: PCA features.
        self.assertIn("Pca", self.reports("pca")[0]["scenario"])
        self.assertTrue((self.out / "figures" / "sweep.png").is_file())
        table = compare_runs([self.out])
        self.assertIn(f"{self.out}: full", table)

    def test_a_bad_variant_is_reported_and_the_others_run(self):
        bad = json.loads((self.out / "sweep.json").read_text())[
            "variants"]["bad"]
        self.assertEqual([r["ok"] for r in bad["runs"]], [False, False])
        self.assertIn("no_such_ablation.yaml' does not exist",
                      bad["runs"][0]["error"])
        self.assertEqual(bad["numbers"], {})
        self.assertIn("no_such_ablation.yaml' does not exist",
                      (self.out / "sweep.md").read_text())

    def test_a_rerun_repeats_no_complete_run(self):
        reports = list((self.out / "runs").glob("*/seed_*/report.json"))
        before = {p: p.stat().st_mtime_ns for p in reports}
        with contextlib.chdir(ROOT):
            body = run_sweep(self.sweep, self.out, workers=2)
        self.assertEqual(body["counts"]["ran"], 0)
        self.assertEqual(body["counts"]["skipped"], 4)
        self.assertEqual({p: p.stat().st_mtime_ns for p in reports}, before)
        # A run whose scenario changed is no longer complete.
        (self.dir / "other.yaml").write_text(SWEEP.replace(
            "salt_pepper: [0.0]", "salt_pepper: [0.0, 0.1]"))
        from mns_drake.sweeps.runs import plan_sweep
        with contextlib.chdir(ROOT):
            runs = plan_sweep(load_sweep(self.dir / "other.yaml"), self.out)
        self.assertFalse(any(r.complete() for r in runs))

    def test_a_killed_worker_has_its_run_done_again(self):
        out = self.dir / "killed"
        sweep = load_sweep(self.dir / "sweep.yaml")
        sweep.variants = sweep.variants[:1]
        killed = []

        def kill_one(client):
            def later():
                time.sleep(4.0)         # both runs are under way
                pid = worker_pids(client)[0]
                os.kill(pid, signal.SIGKILL)
                killed.append(pid)
            threading.Thread(target=later, daemon=True).start()

        with contextlib.chdir(ROOT):
            body = run_sweep(sweep, out, workers=2, on_submitted=kill_one)
        self.assertEqual(len(killed), 1)
        self.assertEqual(body["counts"]["ran"], 2, body)
        for seed in (0, 1):
            self.assertTrue((out / "runs" / "full" / f"seed_{seed}"
                             / "report.json").is_file())
        # Nothing half-written is left beside the runs.
        self.assertEqual(list(out.glob("runs/**/.*partial*")), [])


class TestLocalCluster(unittest.TestCase):
    def test_every_process_of_the_cluster_listens_on_loopback_only(self):
        from test_reliability import listening_sockets_of

        from mns_drake.distributed.cluster import dask_client
        with dask_client(workers=2) as client:
            pids = [os.getpid(), *worker_pids(client)]
            sockets = set().union(*(listening_sockets_of(p) for p in pids))
        self.assertTrue(sockets)
        loopback = {"0100007F", "00000000000000000000000001000000"}
        self.assertEqual({a for a, _ in sockets} - loopback, set(), sockets)


class TestInterruptedSweep(unittest.TestCase):
    def test_ctrl_c_keeps_the_completed_runs_and_a_rerun_skips_them(self):
        d = pathlib.Path(tempfile.mkdtemp())
        self.addCleanup(shutil.rmtree, d, True)
        (d / "s.yaml").write_text("scenarios: [tests/sweeps/tiny.yaml]\n"
                                  "seeds: [0, 1, 2, 3]\n")
        out = d / "out"
        process = subprocess.Popen(
            [sys.executable, "-m", "mns_drake.cli", "sweep",
             str(d / "s.yaml"), "--out", str(out), "--workers", "1",
             "--quiet"], cwd=ROOT, stderr=subprocess.PIPE, text=True)
        first = out / "runs" / "full" / "seed_0" / "report.json"
        deadline = time.monotonic() + 240
        while not first.is_file() and time.monotonic() < deadline:
            time.sleep(0.5)
        process.send_signal(signal.SIGINT)
        _, stderr = process.communicate(timeout=120)
        self.assertEqual(process.returncode, 130, stderr)
        self.assertIn("mns-drake: interrupted", stderr)
        done = sorted(p.parent.name for p in
                      out.glob("runs/full/seed_*/scenario.sha256"))
        self.assertIn("seed_0", done)
        self.assertLess(len(done), 4)
        with contextlib.chdir(ROOT):
            body = run_sweep(load_sweep(d / "s.yaml"), out, workers=2)
        self.assertEqual(body["counts"]["skipped"], len(done))
        self.assertEqual(body["counts"]["ran"], 4 - len(done))


class TestTune(unittest.TestCase):
    def test_tune_runs_resumes_and_its_best_overlay_loads(self):
        out = pathlib.Path(tempfile.mkdtemp())
        self.addCleanup(shutil.rmtree, out, True)
        with contextlib.chdir(ROOT):
            tune = load_tune("tests/sweeps/tiny_tune.yaml")
            first = run_tune(tune, out, trials=4, workers=2)
            self.assertEqual(first["complete_trials"], 4)
            numbers = [t["number"] for t in first["trials"]]
            resumed = run_tune(tune, out, trials=6, workers=2)
            scenario = load_scenario(["tests/sweeps/tiny.yaml",
                                      out / "best.yaml"])
        self.assertEqual(resumed["complete_trials"], 6)
        # The first four trials are kept, not run again.
        self.assertEqual([t["number"] for t in resumed["trials"]][:4],
                         numbers)
        self.assertEqual(len(list(out.glob("trials/*/seed_0/report.json"))),
                         6)
        best = resumed["best_params"]
        self.assertEqual(scenario.stsp.tau, best["stsp.tau"])
        self.assertEqual(scenario.f5.vigilance, best["f5.vigilance"])
        values = [t["value"] for t in resumed["trials"]]
        self.assertEqual(resumed["best_value"], max(values))
        for figure in ("optimization_history.png", "param_importances.png"):
            self.assertTrue((out / "figures" / figure).is_file())
        self.replay_tune_on(out / "trials")

    def replay_tune_on(self, runs):
        """A tune over replays of saved runs (the trials' above): each
        trial's value is its recall pooled over the runs, as replaying
        them directly gives; the tune file's own values are the baseline,
        and the best trial's and the baseline's are read on held-out
        runs."""
        import yaml

        from mns_drake.pipeline.replay import replay_recall
        from mns_drake.sweeps.tune import (
            objective_value,
            overlay,
            pooled_report,
        )
        out = runs.parent / "replay_tune"
        tuned = sorted(runs.glob("000[0-3]/seed_0"))
        held = sorted(runs.glob("000[45]/seed_0"))
        (runs.parent / "replay.yaml").write_text(f"""
replay: ["{runs}/000[0-3]/seed_0"]
held_out: ["{runs}/000[45]/seed_0"]
set: "{{stsa: {{own_view_loose_end_vigilance: 0}}}}"
parameters:
  - {{field: stsa.own_view_end_vigilance, low: 0.5, high: 0.9999}}
  - {{field: pf.path_vigilance, low: 0.0, high: 0.95}}
objective:
  - {{path: recall.per_view.v0.recall_rate_pct, weight: 1.0}}
  - {{path: recall.per_view.v1.recall_rate_pct, weight: 1.0}}
trials: 4
""")
        tune = load_tune(runs.parent / "replay.yaml")
        body = run_tune(tune, out, workers=2)
        self.assertEqual(body["complete_trials"], 4)
        self.assertEqual(body["replay"], [str(r.resolve()) for r in tuned])
        self.assertEqual(len(list(out.glob("trials/*/replay.json"))), 4)
        self.assertFalse(list(out.glob("trials/*/seed_*")))

        def pooled(runs, params):
            return pooled_report([replay_recall(
                r, overrides="{stsa: {own_view_loose_end_vigilance: 0}}",
                extra=[("params", yaml.safe_dump(overlay(params)))])
                for r in runs])

        best = body["best_params"]
        self.assertEqual(objective_value(tune, [pooled(tuned, best)]),
                         body["best_value"])
        self.assertEqual(objective_value(tune, [pooled(tuned, {})]),
                         body["baseline"]["value"])
        self.assertEqual(objective_value(tune, [pooled(held, best)]),
                         body["held_out"]["best"]["value"])
        self.assertEqual(body["held_out"]["baseline"]["per_view"]["v0"][
            "trials"], sum(json.loads((r / "report.json").read_text())[
                "recall"]["per_view"]["v0"]["trials"] for r in held))
        # A field the model fixed is refused before any trial, naming it.
        (runs.parent / "bad.yaml").write_text(f"""
replay: ["{runs}/0000/seed_0"]
parameters: [{{field: stsa.vigilance, low: 0.7, high: 0.9}}]
""")
        with self.assertRaisesRegex(ScenarioError,
                                    "parameters: .*stsa.vigilance"):
            run_tune(load_tune(runs.parent / "bad.yaml"),
                     runs.parent / "bad_out", workers=2)
        self.assertFalse((runs.parent / "bad_out" / "trials").exists())
        # The values differ between trials (a one-babble scenario's PF
        # recalls a primitive only under a loose path test): the
        # parameters reach the replayed tests.
        self.assertGreater(len({t["value"] for t in body["trials"]}), 1)


class TestSweepInput(unittest.TestCase):
    def test_the_checked_in_sweep_and_tune_files_load_and_plan(self):
        from mns_drake.sweeps.runs import plan_sweep
        with contextlib.chdir(ROOT):
            for path in sorted(
                    pathlib.Path("scenarios/sweeps").glob("*.yaml")):
                if path.name.startswith("tune"):
                    load_tune(path)
                    continue
                runs = plan_sweep(load_sweep(path), "/nonexistent")
                self.assertTrue(runs, path)
                self.assertEqual([r.error for r in runs if r.error], [],
                                 path)

    def test_bad_sweep_and_tune_files_are_one_line_exit_2(self):
        d = pathlib.Path(tempfile.mkdtemp())
        self.addCleanup(shutil.rmtree, d, True)
        cases = {
            "variants: [{name: a, overlay: [x.yaml]}]":
                "unknown sweep field 'variants[0].overlay'",
            "seeds: [0, 0]": "'seeds'",
            "variants: [{name: a}, {name: a}]": "'variants[1].name'",
            "seeds: one": "'seeds' = 'one' must be a list",
        }

        def refused(command, cases):
            for text, needle in cases.items():
                (d / "f.yaml").write_text(text)
                result = cli(command, str(d / "f.yaml"), "--out",
                             str(d / "o"))
                self.assertEqual(result.returncode, 2, (text, result.stderr))
                self.assertEqual(len(result.stderr.strip().splitlines()), 1)
                self.assertIn(needle, result.stderr)
                self.assertFalse((d / "o").exists())
        refused("sweep", cases)
        (d / "s.yaml").write_text("seeds: one")
        (d / "t.yaml").write_text(
            "parameters: [{field: stsp.no_such, low: 0, high: 1}]")
        result = cli("tune", str(d / "t.yaml"), "--out", str(d / "o"))
        self.assertEqual(result.returncode, 2)
        self.assertIn("'parameters[0].field'", result.stderr)
        run = d / "run"
        run.mkdir()
        (run / "report.json").write_text("{}")
        stsa = "parameters: [{field: stsa.own_view_end_vigilance, low: 0.5, " \
               "high: 0.9}]\n"
        replay_cases = {
            f"replay: ['{d}/no_such_*']\n" + stsa: "'replay[0]'",
            f"replay: ['{run}']\nparameters: [{{field: stsp.tau, "
            "low: 0.001, high: 0.01}]": "'parameters[0].field'",
            f"replay: ['{run}']\nheld_out: ['{run}']\n" + stsa:
                "'held_out'",
            f"replay: ['{run}']\nscenarios: [scenarios/quick.yaml]\n" + stsa:
                "'scenarios'",
            f"held_out: ['{run}']\n" + stsa: "'held_out'",
        }
        refused("tune", replay_cases)
        result = cli("sweep", str(d / "s.yaml"), "--out", str(d / "o"),
                     "--workers", "0")
        self.assertEqual(result.returncode, 2)
        self.assertIn("--workers 0", result.stderr)


if __name__ == "__main__":
    unittest.main()
