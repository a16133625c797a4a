"""model.npz: round trip, atomic writes, and clear errors for bad files."""

import json
import os
import pathlib
import signal
import subprocess
import sys
import tempfile
import textwrap
import unittest

import numpy as np

from mns_drake.areas.stsp import make_channel
from mns_drake.learning.motor_classes import MotorClasses
from mns_drake.learning.tgar_am import TGARAM
from mns_drake.persistence import (
    MODEL_SCHEMA,
    ModelFileError,
    load_model,
    save_model,
)
from mns_drake.scenario import STSpConfig

ROOT = pathlib.Path(__file__).resolve().parents[1]


def learned_things():
    rng = np.random.default_rng(0)
    channel = make_channel(STSpConfig(warm_up_frames=20))
    for _ in range(60):
        channel.step(rng.uniform(size=1200))
    repertoire = MotorClasses(covariance_floor=1e-2)
    line = np.linspace(0, 1, 30)[:, None] * np.ones((1, 6))
    repertoire.learn_segment(line)
    repertoire.learn_segment(line[::-1])
    memory = TGARAM()
    memory.memorize(line[:, :3], ("v1", 0))
    memory.associate(("v1", 0), 0)
    return {"stsp": {"v0": channel}, "f5": repertoire, "am": memory,
            "segments": [(3, 40, 0)]}


class TestPersistence(unittest.TestCase):
    def setUp(self):
        self.dir = pathlib.Path(tempfile.mkdtemp())
        self.path = self.dir / "model.npz"

    def test_round_trip_gives_identical_results(self):
        learned = learned_things()
        save_model(self.path, scenario_yaml="random_seed: 1\n",
                   learned=learned)
        loaded, scenario = load_model(self.path)
        self.assertEqual(scenario, "random_seed: 1\n")
        x = np.random.default_rng(1).uniform(size=(3, 1200))
        a, b = learned["stsp"]["v0"], loaded["stsp"]["v0"]
        np.testing.assert_array_equal(a.model.transform(x),
                                      b.model.transform(x))
        self.assertEqual(a.segmenter_.segments_, b.segmenter_.segments_)
        line = np.linspace(0, 1, 40)[:, None] * np.ones((1, 6))
        self.assertEqual(learned["f5"].classify(line),
                         loaded["f5"].classify(line))
        np.testing.assert_array_equal(learned["f5"].classes_[1].generate(20),
                                      loaded["f5"].classes_[1].generate(20))
        self.assertEqual(loaded["am"].recall_hetero(("v1", 0)), 0)
        self.assertEqual(loaded["segments"], [(3, 40, 0)])
        # Learning goes on from a loaded model as from the original.
        y = np.random.default_rng(2).uniform(size=1200)
        a.step(y)
        b.step(y)
        np.testing.assert_array_equal(a.model.W_, b.model.W_)

    def test_a_file_from_before_a_field_was_added_loads_its_default(self):
        """A model saved before the segmenter had its valley fields (the
        file's metadata lacks them) loads with their defaults and segments
        on; nothing else in it changes."""
        learned = learned_things()
        save_model(self.path, scenario_yaml="", learned=learned)
        with np.load(self.path) as archive:
            arrays = {k: archive[k] for k in archive.files}
        metadata = json.loads(arrays.pop("metadata").tobytes())
        state = metadata["learned"]["stsp"]["__dict__"][0][1]["state"]
        for segmenter in ("segmenter_", "baseline_"):
            for field in ("valley_ratio", "valley_rise", "valley_frames",
                          "_queue", "_previous", "_peak"):
                del state[segmenter]["state"][field]
        np.savez(self.path, metadata=np.frombuffer(
            json.dumps(metadata).encode(), dtype=np.uint8), **arrays)
        loaded, _ = load_model(self.path)
        channel = loaded["stsp"]["v0"]
        self.assertEqual(channel.segmenter_.valley_frames, 3)
        self.assertEqual(channel.segmenter_.segments_,
                         learned["stsp"]["v0"].segmenter_.segments_)
        channel.step(np.random.default_rng(2).uniform(size=1200))

    def test_framing_and_tolerant_features_round_trip(self):
        """A channel's framing reference and view-tolerant features are
        saved and loaded; a file from before they existed (its metadata
        lacks them) loads without them and steps on."""
        from mns_drake.perception.framing import FramingReference
        rng = np.random.default_rng(0)
        channel = make_channel(STSpConfig(warm_up_frames=20),
                               tolerant_dictionary=30)
        channel.framing_reference_ = FramingReference(
            rng.uniform(size=(60, 80)), 1.5)
        for _ in range(40):
            channel.step(rng.uniform(size=1200),
                         learn_from=rng.uniform(size=1200))
        save_model(self.path, scenario_yaml="", learned={"stsp": channel})
        loaded = load_model(self.path)[0]["stsp"]
        np.testing.assert_array_equal(loaded.framing_reference_[0],
                                      channel.framing_reference_.frame)
        self.assertEqual(loaded.framing_reference_[1], 1.5)
        np.testing.assert_array_equal(loaded.tolerant_model.W_,
                                      channel.tolerant_model.W_)
        with np.load(self.path) as archive:
            arrays = {k: archive[k] for k in archive.files}
        metadata = json.loads(arrays.pop("metadata").tobytes())
        state = metadata["learned"]["stsp"]["state"]
        for field in ("framing_reference_", "framing_seen_",
                      "framing_warp_", "tolerant_model",
                      "tolerant_features_", "tolerant_pending_",
                      "_tolerant_shared", "tolerant_input"):
            state.pop(field, None)
        np.savez(self.path, metadata=np.frombuffer(
            json.dumps(metadata).encode(), dtype=np.uint8), **arrays)
        old = load_model(self.path)[0]["stsp"]
        self.assertIsNone(old.framing_reference_)
        self.assertIsNone(old.tolerant_model)
        self.assertEqual(old.tolerant_input, "image")
        old.frozen_copy().step(rng.uniform(size=1200))
        # A model's scenario written before the body-part input read
        # images (scenario/loading.py, upgrade_model_scenario).
        from mns_drake.scenario import load_scenario
        self.assertEqual(load_scenario(
            base=("model file", "viewpoint_variety: {azimuth_deg: 20.0}"),
            overrides="viewpoint_variety: {body_parts_gamma: 2.0}")
            .viewpoint_variety.tolerant_input, "image")

    def test_a_model_file_written_before_the_typed_blocks_loads(self):
        """tests/data/model_before_typed_blocks.npz was written by the code
        of commit 639c543: its channel has no view-tolerant or framing
        fields, its repertoires no Baum-Welch tolerance, its FixedHMMs
        keep their states in a TGARM, and its scenario names the feature
        block, the F5 model and each perspective's kind as strings.
        Loading fills each in (persistence.ADDED_FIELDS), and each works."""
        from mns_drake.learning.gaussians import GaussianNodes
        from mns_drake.scenario import (
            FixedHmm,
            ImageRotation,
            IncKsfa,
            load_scenario,
        )
        path = ROOT / "tests" / "data" / "model_before_typed_blocks.npz"
        learned, scenario_yaml = load_model(path)
        channel = learned["stsp"]["v0"]
        self.assertIsNone(channel.tolerant_model)
        self.assertIsNone(channel.framing_reference_)
        self.assertEqual(channel.tolerant_pending_, [])
        channel.frozen_copy().step(np.zeros(48))
        t = np.linspace(0, 1, 30)[:, None]
        O = np.hstack([np.sin(3 * t), np.cos(2 * t), t])
        self.assertEqual(learned["f5"].tol, 1e-2)
        self.assertEqual(learned["f5"].classify(O)[0], 0)
        fixed = learned["fixed"]
        self.assertEqual((fixed.model, fixed.n_iter), ("fixed_hmm", 15))
        for model in fixed.classes_:
            self.assertIsInstance(model.states_, GaussianNodes)
            self.assertFalse(hasattr(model, "map_"))
            path, log_p = model.decode(O)
            self.assertTrue(np.isfinite(log_p))
            self.assertTrue(np.all(np.diff(path) >= 0))     # left to right
            self.assertTrue(np.all(np.isfinite(model.generate(10))))
        # Learning goes on: a new segment re-trains with today's loop.
        fixed.learn_segment(O[::-1])
        scenario = load_scenario(base=(f"model file '{path}'",
                                       scenario_yaml))
        self.assertEqual(scenario.f5.model, FixedHmm(n_states=7))
        self.assertEqual(scenario.stsp.features, IncKsfa(gamma=0.3))
        self.assertEqual(scenario.perspectives[-1],
                         ImageRotation(name="r1", roll_deg=30.0))

    def test_missing_truncated_corrupt_and_wrong_version_files(self):
        with self.assertRaisesRegex(ModelFileError, "does not exist"):
            load_model(self.dir / "nothing.npz")
        save_model(self.path, scenario_yaml="", learned=learned_things())
        data = self.path.read_bytes()
        truncated = self.dir / "truncated.npz"
        truncated.write_bytes(data[:len(data) // 2])
        with self.assertRaisesRegex(ModelFileError,
                                    "truncated.npz' is truncated or corrupt"):
            load_model(truncated)
        corrupt = self.dir / "corrupt.npz"
        corrupt.write_bytes(b"not a model" * 100)
        with self.assertRaisesRegex(ModelFileError, "corrupt"):
            load_model(corrupt)
        old = self.dir / "old.npz"
        meta = (f'{{"schema": {MODEL_SCHEMA + 1}, "scenario": "", '
                '"learned": {}, "arrays": {}}').encode()
        np.savez(old, metadata=np.frombuffer(meta, np.uint8))
        with self.assertRaisesRegex(ModelFileError, "schema version 2"):
            load_model(old)

    def test_a_killed_writer_leaves_the_previous_file(self):
        save_model(self.path, scenario_yaml="first", learned={"x": 1})
        before = self.path.read_bytes()
        # A writer that stalls halfway through writing its temporary file.
        script = textwrap.dedent(f"""
            import os, sys, time
            import mns_drake.persistence as p
            real = os.fdopen
            def slow(fd, mode):
                f = real(fd, mode)
                write = f.write
                def stalled(data):
                    write(data[:len(data) // 2]); f.flush()
                    print("stalled", flush=True); time.sleep(60)
                f.write = stalled
                return f
            p.os.fdopen = slow
            p.save_model({str(self.path)!r}, scenario_yaml="second",
                         learned={{"x": list(range(100000))}})
        """)
        writer = subprocess.Popen([sys.executable, "-c", script],
                                  stdout=subprocess.PIPE, cwd=ROOT)
        self.assertEqual(writer.stdout.readline().strip(), b"stalled")
        os.kill(writer.pid, signal.SIGKILL)
        writer.wait()
        self.assertEqual(self.path.read_bytes(), before)
        self.assertEqual(load_model(self.path)[1], "first")


if __name__ == "__main__":
    unittest.main()


class TestRecallCommandInput(unittest.TestCase):
    def run_recall(self, model, out):
        return subprocess.run(
            [sys.executable, "-m", "mns_drake.cli", "recall", "--model",
             str(model), "--out", str(out)], cwd=ROOT, capture_output=True,
            text=True, timeout=120)

    def test_a_bad_model_file_is_one_line_exit_2_and_nothing_written(self):
        folder = pathlib.Path(tempfile.mkdtemp())
        out = folder / "out"
        result = self.run_recall(folder / "missing.npz", out)
        self.assertEqual(result.returncode, 2)
        self.assertEqual(result.stderr.strip().count("\n"), 0, result.stderr)
        self.assertIn("missing.npz' does not exist", result.stderr)
        # A model file without the pathways (not from a full run).
        partial = folder / "partial.npz"
        save_model(partial, scenario_yaml="random_seed: 1\n",
                   learned=learned_things())
        before = partial.read_bytes()
        result = self.run_recall(partial, out)
        self.assertEqual(result.returncode, 2, result.stderr)
        self.assertEqual(result.stderr.strip().count("\n"), 0, result.stderr)
        self.assertIn("partial.npz' lacks", result.stderr)
        self.assertEqual(partial.read_bytes(), before)
        self.assertFalse((out / "report.json").exists())
