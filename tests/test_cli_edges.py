"""Bad input on the command line, class by class: each gives one line
naming what is wrong, exit status 2, and writes nothing (or, for an
interrupted run, leaves what was there whole)."""

import contextlib
import os
import pathlib
import shutil
import signal
import subprocess
import sys
import tempfile
import time
import unittest

import numpy as np
import psutil

ROOT = pathlib.Path(__file__).resolve().parents[1]
# The output folder is checked first: no model (nor run) need exist.
NO_MODEL = "no_such_model.npz"
# A scenario that fails fast if it is ever simulated by mistake.
TINY = ("{babbling: {actions: [RAR90], repetitions: 1}, perspectives: [], "
        "recall: {salt_pepper: [0.0]}}")


def cli(*args, timeout=120):
    return subprocess.run([sys.executable, "-m", "mns_drake.cli", *args],
                          cwd=ROOT, capture_output=True, text=True,
                          timeout=timeout)


class TestBadInput(unittest.TestCase):
    def setUp(self):
        self.dir = pathlib.Path(tempfile.mkdtemp())
        self.addCleanup(shutil.rmtree, self.dir, True)

    def assert_refused(self, result, *needles):
        self.assertEqual(result.returncode, 2, result.stderr)
        lines = result.stderr.strip().splitlines()
        # Drake's Meshcat announces itself on stderr before the check.
        lines = [x for x in lines if not x.startswith("INFO:drake:")]
        self.assertEqual(len(lines), 1, result.stderr)
        self.assertTrue(lines[0].startswith("mns-drake: error: "), lines)
        for needle in needles:
            self.assertIn(needle, lines[0])
        self.assertNotIn("Traceback", result.stderr)

    def test_a_scenario_file_of_random_bytes(self):
        noise = self.dir / "noise.yaml"
        noise.write_bytes(b"\xff" + np.random.default_rng(1).bytes(2000))
        out = self.dir / "out"
        self.assert_refused(cli("run", str(noise), "--out", str(out)),
                            "noise.yaml", "not UTF-8")
        self.assertFalse(out.exists())

    def test_a_scenario_path_that_is_a_folder(self):
        self.assert_refused(cli("run", str(self.dir), "--out",
                                str(self.dir / "out")), "is a folder")

    def test_a_wrong_type_names_the_field_and_the_type(self):
        self.assert_refused(cli("run", "--set", "stsp: {image_width: wide}",
                                "--out", str(self.dir / "out")),
                            "'stsp.image_width'", "must be an integer",
                            "--set")

    def test_bad_set_yaml_says_set(self):
        self.assert_refused(cli("run", "--set", "{a: [1", "--out",
                                str(self.dir / "out")),
                            "--set is not valid YAML")

    def test_huge_and_empty_values(self):
        self.assert_refused(cli("run", "--set", "{random_seed: 1e400}",
                                "--out", str(self.dir / "out")),
                            "'random_seed'")
        self.assert_refused(cli("run", "--set",
                                "babbling: {repetitions: 100000}", "--out",
                                str(self.dir / "out")),
                            "'babbling.repetitions'", "1..100")
        self.assert_refused(cli("run", "--set", "babbling: {actions: []}",
                                "--out", str(self.dir / "out")),
                            "'babbling.actions'")
        self.assert_refused(cli("run", "--set", TINY, "--out", ""),
                            "--out is empty")

    def test_a_log_signals_pattern_that_matches_no_port(self):
        out = self.dir / "out"
        result = cli("run", "--set", "{log_signals: [stsp_v0.no_such_port]}",
                     "--out", str(out))
        self.assert_refused(result, "'log_signals[0]'", "no_such_port",
                            "stsp_v0.slow_features")
        self.assertFalse(out.exists())
        # A port of an area built only after babbling is checked as well.
        self.assert_refused(cli("run", "--set", "{log_signals: [aip.nope]}",
                                "--out", str(out)), "aip.nope", "aip.")
        self.assertFalse(out.exists())

    def test_out_is_a_file_or_cannot_be_written(self):
        blocker = self.dir / "a_file"
        blocker.write_text("keep me")
        for args in (("run", "--set", TINY), ("recall", "--model", NO_MODEL),
                     ("views", "--model", NO_MODEL)):
            self.assert_refused(cli(*args, "--out", str(blocker)),
                                "is a file, not a folder")
            self.assert_refused(cli(*args, "--out", str(blocker / "sub")),
                                "cannot be made")
        self.assertEqual(blocker.read_text(), "keep me")
        # /proc takes no new files, whoever runs the test (root too).
        self.assert_refused(cli("run", "--set", TINY, "--out",
                                "/proc/mns_drake_out"), "cannot be written")

    def test_plot_out_is_a_folder(self):
        self.assert_refused(cli("plot", "no_such_run", "f5.node_count",
                                "--out", str(self.dir)),
                            "is a folder, not a file")

    def test_a_model_that_is_a_folder_or_not_a_model(self):
        self.assert_refused(cli("recall", "--model", str(self.dir),
                                "--out", str(self.dir / "out")),
                            "model file")
        fake = self.dir / "model.npz"
        fake.write_bytes(b"PK\x03\x04 not really a zip")
        self.assert_refused(cli("views", "--model", str(fake), "--out",
                                str(self.dir / "out")), "model.npz")


class TestInterruptedRun(unittest.TestCase):
    def test_an_interrupted_run_exits_130_and_keeps_the_old_model(self):
        # Early, while the Dask cluster starts (Dask swallowed the
        # interrupt there, or printed its own tracebacks), and later,
        # while the shards babble.
        for delay in (0.5, 4.0):
            with self.subTest(delay=delay):
                self._interrupt_after(delay)

    def test_leaving_kills_children_forked_while_it_stops_them(self):
        # A child forking a grandchild every 2 ms (a Dask cluster
        # starting, faster): leaving on Ctrl-C stops and kills every
        # one, those forked while the first were being stopped too (once
        # one outlived a run and printed the resource tracker's
        # tracebacks; listed once, 11 of 472 outlived this).
        pids = pathlib.Path(tempfile.mkdtemp()) / "pids"
        self.addCleanup(shutil.rmtree, pids.parent, True)
        spawner = (
            "import subprocess, sys, time\n"
            f"with open({str(pids)!r}, 'a') as f:\n"
            "    while True:\n"
            "        p = subprocess.Popen([sys.executable, '-c', "
            "'import time; time.sleep(60)'], stdout=subprocess.DEVNULL, "
            "stderr=subprocess.DEVNULL)\n"
            "        f.write(f'{p.pid}\\n'); f.flush()\n"
            "        time.sleep(0.002)\n")
        leave = (
            "import subprocess, sys, time\n"
            f"subprocess.Popen([sys.executable, '-c', {spawner!r}], "
            "stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)\n"
            "time.sleep(1.0)\n"
            "from mns_drake.cli import _leave\n"
            "_leave('left')\n")
        run = subprocess.run([sys.executable, "-c", leave], cwd=ROOT,
                             capture_output=True, text=True, timeout=60)
        self.assertEqual(run.returncode, 130, run.stderr)
        forked = [int(line) for line in pids.read_text().split()]
        self.assertGreater(len(forked), 50)
        time.sleep(0.5)
        alive = []
        for pid in forked:
            with contextlib.suppress(psutil.Error):
                p = psutil.Process(pid)
                if p.status() != psutil.STATUS_ZOMBIE:
                    alive.append(p)
        for p in alive:
            p.kill()
        self.assertEqual(alive, [])

    def _interrupt_after(self, delay):
        out = pathlib.Path(tempfile.mkdtemp())
        self.addCleanup(shutil.rmtree, out, True)
        # What an earlier run left (its content does not matter here).
        before = np.random.default_rng(2).bytes(4096)
        (out / "model.npz").write_bytes(before)
        process = subprocess.Popen(
            [sys.executable, "-m", "mns_drake.cli", "run",
             "scenarios/quick.yaml", "--out", str(out)],
            cwd=ROOT, stderr=subprocess.PIPE, text=True)
        # Wait until it simulates (its figures folder is made just before).
        deadline = time.monotonic() + 60
        while not (out / "figures").exists() and time.monotonic() < deadline:
            time.sleep(0.2)
        time.sleep(delay)
        children = psutil.Process(process.pid).children(recursive=True)
        os.kill(process.pid, signal.SIGINT)
        _, stderr = process.communicate(timeout=60)
        self.assertEqual(process.returncode, 130, stderr)
        self.assertIn("mns-drake: interrupted", stderr)
        self.assertNotIn("Traceback", stderr)
        # Neither relaunched (it was, and printed tracebacks) nor warning.
        self.assertNotIn("resource_tracker", stderr)
        self.assertEqual((out / "model.npz").read_bytes(), before)
        # No worker outlives it.
        _, alive = psutil.wait_procs(children, timeout=10)
        self.assertEqual(alive, [])

if __name__ == "__main__":
    unittest.main()
