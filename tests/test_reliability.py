"""Determinism and where Meshcat listens."""

import json
import pathlib
import shutil
import subprocess
import sys
import unittest

from mns_drake.experiment import make_meshcat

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
                            "diagrams/quick.yaml", "--set",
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


if __name__ == "__main__":
    unittest.main()


class TestProgress(unittest.TestCase):
    def test_progress_bar_and_quiet(self):
        tiny = ("{babbling: {actions: [RAR90], repetitions: 1}, "
                "perspectives: [], recall: {salt_pepper: [0.0]}}")
        for quiet in (False, True):
            out = OUT / f"progress_{quiet}"
            shutil.rmtree(out, ignore_errors=True)
            result = subprocess.run(
                [sys.executable, "-m", "mns_drake.cli", "run", "--set", tiny,
                 "--out", str(out)] + (["--quiet"] if quiet else []),
                cwd=ROOT, capture_output=True, text=True, timeout=600)
            self.assertEqual(result.returncode, 0, result.stderr)
            shown = "babbling:" in result.stderr and "sim s" in result.stderr
            self.assertEqual(shown, not quiet)
