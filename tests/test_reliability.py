"""Determinism and where Meshcat listens."""

import json
import os
import pathlib
import shutil
import subprocess
import sys
import time
import unittest

from mns_drake.pipeline.simulation import make_meshcat

ROOT = pathlib.Path(__file__).resolve().parents[1]
OUT = ROOT / "tests" / "artifacts"


def numbers(report):
    """The report without its timings."""
    report = dict(report)
    report.pop("timing")
    return report


class TestDeterminism(unittest.TestCase):
    def test_same_scenario_and_seed_give_the_same_report(self):
        reports = []
        for run in ("determinism_a", "determinism_b"):
            out = OUT / run
            shutil.rmtree(out, ignore_errors=True)
            subprocess.run([sys.executable, "-m", "mns_drake.cli", "run",
                            "scenarios/quick.yaml", "--set",
                            "{babbling: {actions: [RAR90], repetitions: 1},"
                            " recall: {salt_pepper: [0.0, 0.2]}}",
                            "--out", str(out)], cwd=ROOT, check=True,
                           capture_output=True, timeout=600)
            reports.append(json.loads((out / "report.json").read_text()))
        self.assertEqual(numbers(reports[0]), numbers(reports[1]))
        self.assertEqual(reports[0]["f5"]["segments_learned"], 2)
        # The noise and the recall phase's order are drawn from the seed.
        self.assertEqual(len(reports[0]["noise"]), 4)


def listening_addresses(port):
    """Local addresses (hex, as in /proc/net/tcp*) listening on ``port``."""
    found = []
    for table in ("/proc/net/tcp", "/proc/net/tcp6"):
        try:
            lines = pathlib.Path(table).read_text().splitlines()[1:]
        except OSError:
            continue
        for line in lines:
            local, state = line.split()[1], line.split()[3]
            address, hex_port = local.rsplit(":", 1)
            if state == "0A" and int(hex_port, 16) == port:   # LISTEN
                found.append(address)
    return found


class TestMeshcat(unittest.TestCase):
    def test_binds_to_localhost_by_default(self):
        meshcat = make_meshcat()
        addresses = listening_addresses(meshcat.port())
        self.assertTrue(addresses)
        loopback = {"0100007F", "00000000000000000000000001000000"}
        self.assertTrue(set(addresses) <= loopback, addresses)


def listening_sockets_of(pid) -> set:
    """(hex address, port) of the sockets process ``pid`` listens on."""
    inodes = set()
    for fd in pathlib.Path(f"/proc/{pid}/fd").glob("*"):
        try:
            target = os.readlink(fd)
        except OSError:
            continue
        if target.startswith("socket:["):
            inodes.add(target[8:-1])
    found = set()
    for table in ("/proc/net/tcp", "/proc/net/tcp6"):
        for line in pathlib.Path(table).read_text().splitlines()[1:]:
            fields = line.split()
            if fields[3] == "0A" and fields[9] in inodes:      # LISTEN
                address, port = fields[1].rsplit(":", 1)
                found.add((address, int(port, 16)))
    return found


class TestProgress(unittest.TestCase):
    def test_progress_bar_quiet_and_only_meshcat_listens(self):
        tiny = ("{babbling: {actions: [RAR90], repetitions: 1}, "
                "perspectives: [], recall: {salt_pepper: [0.0]}}")
        loopback = {"0100007F", "00000000000000000000000001000000"}
        # In one process (--workers 1) only Meshcat listens; a sharded
        # recall adds its Dask cluster's scheduler, on loopback too.
        for quiet, workers in ((False, 1), (True, 1), (True, 2)):
            out = OUT / f"progress_{quiet}_{workers}"
            shutil.rmtree(out, ignore_errors=True)
            process = subprocess.Popen(
                [sys.executable, "-m", "mns_drake.cli", "run", "--set",
                 tiny if workers == 1 else tiny.replace(
                     "[0.0]", "[0.0, 0.2]"), "--out", str(out),
                 "--workers", str(workers)]
                + (["--quiet"] if quiet else []),
                cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                text=True)
            listening = set()
            while process.poll() is None:
                try:
                    listening |= listening_sockets_of(process.pid)
                except OSError:
                    pass
                time.sleep(0.5)
            stderr = process.stderr.read()
            self.assertEqual(process.returncode, 0, stderr)
            shown = "babbling:" in stderr and "sim s" in stderr
            self.assertEqual(shown, not quiet)
            ports = {port for _, port in listening}
            if workers == 1:
                self.assertEqual(len(ports), 1, listening)   # Meshcat's
            else:
                self.assertGreater(len(ports), 1, listening)
                report = json.loads((out / "report.json").read_text())
                self.assertEqual(report["timing"]["recall_shards"], 2)
            self.assertTrue({a for a, _ in listening} <= loopback, listening)


class TestNoForgetting(unittest.TestCase):
    """Learning new primitives after the first ones leaves recall of the
    first ones as it was: F5's motor classes and a pathway's TGAR-AM."""

    def test_recall_of_the_first_primitives_is_unchanged(self):
        import numpy as np

        from mns_drake.learning.motor_classes import MotorClasses
        from mns_drake.learning.tgar_am import TGARAM

        rng = np.random.default_rng(0)

        def primitive(start, end, n):
            s = np.linspace(0, 1, n)[:, None]
            return start + s * (end - start) + rng.normal(0, 0.01, (n, 3))

        first = {"up": ([0.0, 0, 0], [1.5, 1.5, 0]),
                 "down": ([1.5, 1.5, 0], [0.0, 0, 0])}
        later = {"side": ([0.0, 0, 0], [0, -1.5, 1.5]),
                 "back": ([0.0, -1.5, 1.5], [0, 0, 0]),
                 "far": ([2.0, 2, 2], [3, 0, 2])}
        probes = {k: primitive(*map(np.array, v), 45)
                  for k, v in first.items()}
        memory, motor = TGARAM(covariance_floor=1e-3), \
            MotorClasses(covariance_floor=1e-3)
        for _ in range(2):
            for label, (a, b) in first.items():
                V = primitive(np.array(a), np.array(b), 40)
                memory.memorize(V, label)
                motor.learn_segment(V)
        before = {k: (memory.recall_auto(V), motor.classify(V))
                  for k, V in probes.items()}
        for _ in range(2):
            for label, (a, b) in later.items():
                V = primitive(np.array(a), np.array(b), 40)
                memory.memorize(V, label)
                motor.learn_segment(V)
        self.assertEqual(len(motor.classes_), 5)
        after = {k: (memory.recall_auto(V), motor.classify(V))
                 for k, V in probes.items()}
        self.assertEqual(after, before)
        self.assertEqual([after[k][0][0] for k in probes], ["up", "down"])


if __name__ == "__main__":
    unittest.main()
