"""Scenario files: defaults, overrides, and one clear error for bad input."""

import pathlib
import subprocess
import sys
import unittest

from pydrake.common.yaml import yaml_dump_typed

from mns_drake.scenario import Scenario, ScenarioError, load_scenario

ROOT = pathlib.Path(__file__).resolve().parents[1]


def cli(*args, cwd=ROOT):
    return subprocess.run([sys.executable, "-m", "mns_drake.cli", *args],
                          cwd=cwd, capture_output=True, text=True,
                          timeout=120)


class TestScenario(unittest.TestCase):
    def test_default_yaml_spells_out_the_built_in_default(self):
        self.assertEqual(yaml_dump_typed(load_scenario(
            [ROOT / "diagrams/default.yaml"])), yaml_dump_typed(Scenario()))

    def test_later_files_override_earlier_ones(self):
        s = load_scenario([ROOT / "diagrams/default.yaml",
                           ROOT / "diagrams/quick.yaml"],
                          overrides="{random_seed: 9}")
        self.assertEqual(s.random_seed, 9)
        self.assertEqual(s.babbling.repetitions, 2)
        self.assertEqual([p.name for p in s.perspectives], ["v1", "v2", "v3"])
        self.assertEqual(s.camera.width, 320)      # from default.yaml

    def test_unknown_field_is_named_with_the_nearest_valid_name(self):
        with self.assertRaisesRegex(ScenarioError,
                                    r"'babbling\.repetitons'.*'repetitions'"):
            load_scenario(overrides="babbling: {repetitons: 2}")
        with self.assertRaisesRegex(ScenarioError,
                                    r"'perspectives\[0\]\.azimuth'"):
            load_scenario(overrides="perspectives: [{azimuth: 3}]")

    def test_out_of_range_values_are_named_with_what_is_allowed(self):
        cases = {
            "robot: {head_tilt_rad: 2.0}": "robot.head_tilt_rad",
            "camera: {width: 4}": "camera.width",
            "babbling: {repetitions: 0}": "babbling.repetitions",
            "babbling: {actions: [RAR45]}": r"babbling.actions\[0\]",
            "babbling: {duration_range_s: [2.0, 1.0]}":
                "babbling.duration_range_s",
            "perspectives: [{name: v1, distance_m: 0.1}]":
                r"perspectives\[0\].distance_m",
            "perspectives: [{name: v0}]": r"perspectives\[0\].name",
            "ground_truth: {speed_threshold_rad_s: 0.5}":
                "ground_truth.speed_threshold_rad_s",
            "robot: {motion: teleport}": "robot.motion",
            "stsp: {features: sift}": "stsp.features",
            "stsp: {tau: -1.0}": "stsp.tau",
            "stsp: {tau: 0.01, tau_end: 0.001}": "stsp.tau_end",
            "stsp: {look_ahead: -1}": "stsp.look_ahead",
            "stsp: {valley_rise: 0.5}": "stsp.valley_rise",
            "camera: {renderer_class: RenderEngineOptix}":
                "camera.renderer_class",
            "stsp: {image_width: 1000}": "stsp.image_width",
            "f5: {model: lstm}": "f5.model",
            "f5: {fixed_states: 1}": "f5.fixed_states",
            "association: {repetitions: 0}": "association.repetitions",
            "association: {actions: [XYZ]}": r"association.actions\[0\]",
            "recall: {schedule: {pause_range_s: [1.0]}}":
                "recall.schedule.pause_range_s",
            "recall: {salt_pepper: [1.5]}": "recall.salt_pepper",
            "recall: {salt_pepper: []}": "recall.salt_pepper",
            "recall: {denoise_median: 4}": "recall.denoise_median",
            "pf: {vigilance: 1.0}": "pf.vigilance",
            "pf: {covariance_floor: 100.0}": "pf.covariance_floor",
            "stsa: {recall_match: -0.1}": "stsa.recall_match",
            "log_signals: [f5]": r"log_signals\[0\]",
            "log_signals: [brain.x]": r"log_signals\[0\]",
        }
        for text, field in cases.items():
            with self.assertRaisesRegex(ScenarioError,
                                        f"'{field}'.*allowed", msg=text):
                load_scenario(overrides=text)

    def test_wrong_type_names_the_file(self):
        with self.assertRaisesRegex(ScenarioError, "overrides"):
            load_scenario(overrides="babbling: {repetitions: many}")

    def test_cli_bad_field_exits_2_with_one_line_and_no_output(self):
        out = ROOT / "tests" / "artifacts" / "bad_run"
        result = cli("run", "--set", "babbling: {repetitons: 2}",
                     "--out", str(out))
        self.assertEqual(result.returncode, 2)
        self.assertEqual(len(result.stderr.strip().splitlines()), 1,
                         result.stderr)
        self.assertIn("babbling.repetitons", result.stderr)
        self.assertNotIn("Traceback", result.stderr)
        self.assertFalse(out.exists())

    def test_cli_missing_file_exits_2(self):
        result = cli("run", "no_such.yaml", "--out", "unused")
        self.assertEqual(result.returncode, 2)
        self.assertIn("no_such.yaml", result.stderr)


if __name__ == "__main__":
    unittest.main()


class TestReplacementUrdf(unittest.TestCase):
    """A missing or malformed URDF names the file (and the line)."""

    def setUp(self):
        import tempfile
        self.dir = pathlib.Path(tempfile.mkdtemp())

    def load(self, text=None, name="robot.urdf"):
        path = self.dir / name
        if text is not None:
            path.write_text(text)
        return load_scenario(overrides=f"robot: {{urdf: '{path}'}}")

    def test_missing(self):
        with self.assertRaisesRegex(ScenarioError,
                                    r"robot\.urdf.*missing\.urdf.*not exist"):
            self.load(name="missing.urdf")

    def test_malformed_names_the_line(self):
        text = (ROOT / "models/darwin_op.urdf").read_text().splitlines()
        text[5] = text[5].replace(">", "", 1)
        with self.assertRaisesRegex(ScenarioError,
                                    r"robot\.urdf.*not well-formed.*line 6"):
            self.load("\n".join(text))

    def test_not_a_darwin_op(self):
        with self.assertRaisesRegex(ScenarioError, "missing the revolute "
                                    "joints r_shoulder_pitch"):
            self.load('<robot name="x"><link name="a"/></robot>')

    def test_negative_mass(self):
        text = (ROOT / "models/darwin_op.urdf").read_text().replace(
            '<mass value="0.9756"/>', '<mass value="-1"/>')
        with self.assertRaisesRegex(ScenarioError, "link 'torso' has a mass"):
            self.load(text)

    def test_drake_rejects_it_with_the_line(self):
        text = (ROOT / "models/darwin_op.urdf").read_text().replace(
            '<parent link="torso"/>', '<parent link="nowhere"/>', 1)
        with self.assertRaisesRegex(ScenarioError,
                                    r"robot\.urdf.*robot\.urdf:\d+"):
            self.load(text)

    def test_the_built_in_model_as_a_file_is_accepted(self):
        s = load_scenario(overrides=f"robot: {{urdf: "
                                    f"'{ROOT / 'models/darwin_op.urdf'}'}}")
        self.assertTrue(s.robot.urdf.endswith("darwin_op.urdf"))

    def test_cli_exits_2(self):
        result = cli("run", "--set", "robot: {urdf: nowhere.urdf}", "--out",
                     str(self.dir / "out"))
        self.assertEqual(result.returncode, 2)
        self.assertIn("nowhere.urdf", result.stderr)
        self.assertFalse((self.dir / "out").exists())
