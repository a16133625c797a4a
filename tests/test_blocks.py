"""Bring your own block: a feature block registered from a module outside
the package, chosen by a scenario, held to its contract before anything
is simulated."""

import json
import os
import pathlib
import shutil
import subprocess
import sys
import tempfile
import textwrap
import unittest

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parents[1]
EXAMPLE = (ROOT / "examples" / "random_sfa_block.py").read_text()
TINY = str(ROOT / "tests" / "sweeps" / "tiny.yaml")
CHOOSE = ('{stsp: {features: !Plugin {name: %s, settings: "%s"}}}')


def cli(*args, env=None, cwd=ROOT):
    # Blocks, not shards, are under test: the recall phase in one process
    # (a local Dask cluster per tiny run costs more than the run).
    if args and args[0] in ("run", "recall") and "--workers" not in args:
        args = (*args, "--workers", "1")
    return subprocess.run([sys.executable, "-m", "mns_drake.cli", *args],
                          cwd=cwd, capture_output=True, text=True,
                          timeout=300, env=env)


class PluginFolder(unittest.TestCase):
    """A temporary folder for a test's plugin modules, and the check that
    the command line refused one: exit 2, one line naming it."""

    def setUp(self):
        self.dir = pathlib.Path(tempfile.mkdtemp())
        self.addCleanup(shutil.rmtree, self.dir, True)

    def module(self, text, name="my_block.py"):
        path = self.dir / name
        path.write_text(textwrap.dedent(text))
        return str(path)

    def refused(self, result, *needles):
        self.assertEqual(result.returncode, 2, result.stderr)
        lines = [x for x in result.stderr.strip().splitlines()
                 if not x.startswith("INFO:drake:")]
        self.assertEqual(len(lines), 1, result.stderr)
        for needle in needles:
            self.assertIn(needle, lines[0])


class TestPluginBlock(PluginFolder):
    def test_a_plugin_block_runs_the_whole_experiment(self):
        plugin = self.module(EXAMPLE)
        out = self.dir / "out"
        # Sharded: the recall's workers import the plugin too.
        result = cli("run", TINY, "--plugin", plugin, "--set",
                     CHOOSE % ("random_sfa", "{n_projections: 32}"),
                     "--out", str(out), "--quiet", "--workers", "2")
        self.assertEqual(result.returncode, 0, result.stderr)
        report = json.loads((out / "report.json").read_text())
        self.assertIn("random_sfa", report["scenario"])
        self.assertIn("n_projections: 32", report["scenario"])
        self.assertEqual(report["timing"]["recall_shards"], 2)
        metadata = json.loads(np.load(out / "model.npz")["metadata"]
                              .tobytes())
        self.assertIn("RandomProjectionSFA", json.dumps(metadata["learned"]))
        with np.load(out / "signals.npz") as signals:
            features = signals["babbling/stsp_v0.slow_features/x"]
        self.assertGreater(np.abs(features).max(), 0.0)
        # Its model is recalled again with the plugin, and refused without.
        self.refused(cli("recall", "--model", str(out / "model.npz"),
                         "--out", str(self.dir / "r")),
                     "RandomProjectionSFA", "--plugin")

    def test_the_block_is_in_the_diagram(self):
        sys.path.insert(0, str(self.dir))
        self.addCleanup(sys.path.remove, str(self.dir))
        from mns_drake.diagram.build import BuildMnsDiagram
        from mns_drake.pipeline.simulation import phase_schedule
        from mns_drake.plugins.registry import load_plugins
        from mns_drake.scenario import load_scenario
        load_plugins([self.module(EXAMPLE)])
        scenario = load_scenario([TINY], overrides=CHOOSE % (
            "random_sfa", "{n_projections: 16}"))
        mns = BuildMnsDiagram(scenario=scenario, phase="babbling",
                              schedule=phase_schedule(scenario, "babbling"))
        context = mns.diagram.CreateDefaultContext()
        for _view, area in mns.stsp.items():
            model = area.channel(area.GetMyContextFromRoot(context)).model
            self.assertEqual(type(model).__name__, "RandomProjectionSFA")
            self.assertEqual(model.n_projections, 16)

    def test_contract_breaks_are_refused_before_anything_runs(self):
        base = EXAMPLE.split("@plugins.register_features")[0]
        cases = {
            "no expand": (base + textwrap.dedent('''
                class NoExpand:
                    n_components = 4
                    def partial_fit(self, X): return self
                    def is_novel(self, x): return False
                @plugins.register_features("broken", NoExpand)
                def make(settings, *, n_components, whiten_tol):
                    return NoExpand()
                '''), "broken", "", ("feature block 'broken'",
                                     "lacks expand")),
            "wrong shapes": (base + textwrap.dedent('''
                class Skewed(RandomProjectionSFA):
                    def expand(self, X):
                        return super().expand(X)[:, :3]
                @plugins.register_features("broken", Skewed)
                def make(settings, *, n_components, whiten_tol):
                    return Skewed(n_components=n_components)
                '''), "broken", "", ("feature block 'broken'", "W_")),
            "wrong class": (base + textwrap.dedent('''
                @plugins.register_features("broken", RandomProjectionSFA)
                def make(settings, *, n_components, whiten_tol):
                    return IncrementalLinearSFA()
                '''), "broken", "", ("made a IncrementalLinearSFA",)),
            "unknown name": (EXAMPLE, "no_such_block", "",
                             ("no feature block of that name",
                              "known: random_sfa")),
            "bad settings": (EXAMPLE, "random_sfa", "{n_projection: 3}",
                             ("unknown feature block 'random_sfa' field "
                              "'n_projection'", "n_projections")),
        }
        for what, (text, name, settings, needles) in cases.items():
            with self.subTest(what):
                out = self.dir / "out"
                result = cli("run", TINY, "--plugin", self.module(text),
                             "--set", CHOOSE % (name, settings),
                             "--out", str(out))
                self.refused(result, *needles)
                self.assertFalse(out.exists())
        self.refused(cli("run", "--plugin", str(self.dir / "nowhere.py"),
                         "--out", str(self.dir / "o")),
                     "--plugin", "nowhere.py", "does not exist")
        self.refused(cli("run", "--plugin", self.module("import nope\n",
                                                        "bad.py"),
                         "--out", str(self.dir / "o")),
                     "cannot be imported", "ModuleNotFoundError")

    def test_an_installed_package_registers_through_its_entry_point(self):
        site = self.dir / "site"
        (site / "my_blocks-1.0.dist-info").mkdir(parents=True)
        (site / "my_blocks.py").write_text(EXAMPLE)
        (site / "my_blocks-1.0.dist-info" / "METADATA").write_text(
            "Metadata-Version: 2.1\nName: my-blocks\nVersion: 1.0\n")
        (site / "my_blocks-1.0.dist-info" / "entry_points.txt").write_text(
            "[mns_drake.blocks]\nrandom_sfa = my_blocks\n")
        env = {**os.environ, "PYTHONPATH": str(site)}
        out = self.dir / "out"
        result = cli("run", TINY, "--set", CHOOSE % (
            "random_sfa", "{n_projections: 8}"), "--out", str(out),
            "--quiet", env=env)
        self.assertEqual(result.returncode, 0, result.stderr)
        self.assertIn("random_sfa", json.loads(
            (out / "report.json").read_text())["scenario"])


if __name__ == "__main__":
    unittest.main()
