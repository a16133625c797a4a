"""Scenario files: defaults, overrides, and one clear error for bad input."""

import dataclasses
import pathlib
import subprocess
import sys
import tempfile
import unittest

import numpy as np
import yaml
from pydrake.common.yaml import yaml_dump_typed

from mns_drake.scenario import Scenario, ScenarioError, load_scenario
from mns_drake.scenario.loading import _TaggedLoader

ROOT = pathlib.Path(__file__).resolve().parents[1]


def cli(*args, cwd=ROOT):
    return subprocess.run([sys.executable, "-m", "mns_drake.cli", *args],
                          cwd=cwd, capture_output=True, text=True,
                          timeout=120)


def unspelled(given, value=None, path="") -> list[str]:
    """The fields of the built-in default scenario that ``given`` (YAML
    data) leaves out: every field of mns-drake's blocks, and each field of
    Drake's config structs that mns-drake sets to other than its default."""
    value = Scenario() if value is None else value
    missing = []
    if dataclasses.is_dataclass(value):
        for f in dataclasses.fields(value):
            where = f"{path}.{f.name}" if path else f.name
            if not isinstance(given, dict) or f.name not in given:
                missing.append(where)
            elif not isinstance(getattr(value, f.name), list):
                missing += unspelled(given[f.name], getattr(value, f.name),
                                     where)
    elif hasattr(type(value), "__fields__"):
        ours, theirs = (yaml.load(yaml_dump_typed(v), Loader=_TaggedLoader)
                        for v in (value, type(value)()))
        missing += [f"{path}.{k}" for k in ours
                    if ours[k] != theirs.get(k) and k not in given]
    return missing


class TestScenario(unittest.TestCase):
    def test_default_yaml_spells_out_the_built_in_default(self):
        self.assertEqual(yaml_dump_typed(load_scenario(
            [ROOT / "scenarios/default.yaml"])), yaml_dump_typed(Scenario()))

    def test_default_yaml_spells_out_every_field(self):
        text = (ROOT / "scenarios/default.yaml").read_text()
        self.assertEqual(unspelled(yaml.load(text, Loader=_TaggedLoader)),
                         [])
        # A section left out is found (loading alone would not: it starts
        # from the built-in defaults).
        data = yaml.load(text, Loader=_TaggedLoader)
        del data["plant"], data["stsp"]["features"]["gamma"]
        self.assertEqual(unspelled(data),
                         ["plant", "stsp.features.gamma"])

    def test_later_files_override_earlier_ones(self):
        s = load_scenario([ROOT / "scenarios/default.yaml",
                           ROOT / "scenarios/quick.yaml"],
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
            "stsp: {features: !IncKsfa {gamma: -1.0}}":
                "stsp.features.gamma",
            "stsp: {features: !Pca {max_rank: 0}}": "stsp.features.max_rank",
            "stsp: {tau: -1.0}": "stsp.tau",
            "stsp: {tau: 0.01, tau_end: 0.001}": "stsp.tau_end",
            "stsp: {look_ahead: -1}": "stsp.look_ahead",
            "stsp: {valley_rise: 0.5}": "stsp.valley_rise",
            "camera: {renderer_class: RenderEngineOptix}":
                "camera.renderer_class",
            "stsp: {image_width: 1000}": "stsp.image_width",
            "f5: {model: !FixedHmm {n_states: 1}}": "f5.model.n_states",
            "f5: {model: !TgarHmm {a0: 1.5}}": "f5.model.a0",
            "perspectives: [!ImageRotation {name: r, roll_deg: 999}]":
                r"perspectives\[0\].roll_deg",
            "association: {repetitions: 0}": "association.repetitions",
            "association: {actions: [XYZ]}": r"association.actions\[0\]",
            "recall: {schedule: {pause_range_s: [1.0]}}":
                "recall.schedule.pause_range_s",
            "recall: {salt_pepper: [1.5]}": "recall.salt_pepper",
            "recall: {salt_pepper: []}": "recall.salt_pepper",
            "recall: {denoise_median: 4}": "recall.denoise_median",
            "recall: {salt_pepper: [0.0, 0.1, 0.104]}": "recall.salt_pepper",
            "recall: {salt_pepper: [0.2, 0.2]}": "recall.salt_pepper",
            "pf: {vigilance: 1.0}": "pf.vigilance",
            "pf: {covariance_floor: 100.0}": "pf.covariance_floor",
            "pf: {path_vigilance: 1.0}": "pf.path_vigilance",
            "stsa: {recall_match: -0.1}": "stsa.recall_match",
            "stsa: {own_view_end_vigilance: 1.0}":
                "stsa.own_view_end_vigilance",
            "stsa: {own_view_loose_end_vigilance: 0.95}":
                "stsa.own_view_loose_end_vigilance",
            "stsa: {own_view_loose_path_vigilance: 1.0}":
                "stsa.own_view_loose_path_vigilance",
            "stsa: {known_view_path_vigilance: -0.5}":
                "stsa.known_view_path_vigilance",
            "recall: {routing: nearest}": "recall.routing",
            "stsa: {own_view_tolerant_end_vigilance: 1.0}":
                "stsa.own_view_tolerant_end_vigilance",
            "stsa: {new_direction_end_vigilance: [0.8, 0.0]}":
                "stsa.new_direction_end_vigilance",
            "stsa: {new_direction_path_vigilance: 1.0}":
                "stsa.new_direction_path_vigilance",
            "stsa: {new_direction_loose_ends: 0}":
                "stsa.new_direction_loose_ends",
            "viewpoint_variety: {block_frames: 0}":
                "viewpoint_variety.block_frames",
            "viewpoint_variety: {n_components: 300}":
                "viewpoint_variety.n_components",
            "stsp: {segmentation_components: 17}":
                "stsp.segmentation_components",
            "viewpoint_variety: {tolerant_input: skeleton}":
                "viewpoint_variety.tolerant_input",
            "viewpoint_variety: {body_parts_gamma: 0}":
                "viewpoint_variety.body_parts_gamma",
            "viewpoint_variety: {detector_pixel_stride: 0}":
                "viewpoint_variety.detector_pixel_stride",
            "viewpoint_variety: {detector_pixel_stride: 9}":
                "viewpoint_variety.detector_pixel_stride",
            "viewpoint_variety: {detector_frame_stride: 0}":
                "viewpoint_variety.detector_frame_stride",
            "viewpoint_variety: {detector_frame_stride: 61}":
                "viewpoint_variety.detector_frame_stride",
            "pf: {vigilance_features: -1}": "pf.vigilance_features",
            "stsa: {vigilance_features: 16, memory: !Plugin {name: m}}":
                "stsa.vigilance_features",
            "log_signals: [f5]": r"log_signals\[0\]",
            "log_signals: [brain.x]": r"log_signals\[0\]",
        }
        for text, field in cases.items():
            with self.assertRaisesRegex(ScenarioError,
                                        f"'{field}'.*allowed", msg=text):
                load_scenario(overrides=text)

    def test_wrong_type_names_the_source_the_field_and_the_type(self):
        cases = {
            "babbling: {repetitions: many}":
                r"^--set: .*'babbling\.repetitions' = 'many' must be an "
                "integer",
            "stsp: {image_width: wide}": r"'stsp\.image_width'.*integer",
            "camera: {fps: fast}": r"'camera\.fps'.*a number",
            "camera: {focal: !FovDegrees {y: wide}}":
                r"'camera\.focal\.y'.*a number",
            "stsa: {enabled: 3}": r"'stsa\.enabled'.*true or false",
            "babbling: {actions: RAR180}": r"'babbling\.actions'.*a list",
            "perspectives: [{name: 3}]": r"'perspectives\[0\]\.name'.*string",
            "stsp: 3": r"'stsp'.*a mapping",
            "stsp: {features: !Sift {}}":
                r"'stsp\.features'.*!Sift.*!IncKsfa, !LinearSfa, !Pca",
            "stsp: {features: !Pca {gamma: 1}}":
                r"unknown scenario field 'stsp\.features\.gamma'",
            "f5: {model: !FixedHmm {n_states: 8.5}}":
                r"'f5\.model\.n_states'.*integer",
        }
        for text, pattern in cases.items():
            with self.assertRaisesRegex(ScenarioError, pattern, msg=text):
                load_scenario(overrides=text)
        # PyYAML reads 1e-3 as a string; Drake, and so the check, a number.
        self.assertEqual(load_scenario(overrides="stsp: {tau: 1e-3}").stsp
                         .tau, 1e-3)

    def test_a_file_that_is_not_yaml_text_is_named(self):
        d = pathlib.Path(tempfile.mkdtemp())
        noise = d / "noise.yaml"
        # Not UTF-8 at its first byte (0xff never is).
        noise.write_bytes(b"\xff" + np.random.default_rng(0).bytes(500))
        with self.assertRaisesRegex(ScenarioError,
                                    r"noise\.yaml' is not UTF-8 text"):
            load_scenario([noise])
        with self.assertRaisesRegex(ScenarioError, "is a folder"):
            load_scenario([d])
        (d / "list.yaml").write_text("[1, 2]\n")
        with self.assertRaisesRegex(ScenarioError, "list.yaml' must hold a "
                                    "mapping"):
            load_scenario([d / "list.yaml"])
        (d / "empty.yaml").write_text("")
        self.assertEqual(load_scenario([d / "empty.yaml"]).random_seed, 0)
        with self.assertRaisesRegex(ScenarioError, r"^--set is not valid "):
            load_scenario(overrides="{a: [1")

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


if __name__ == "__main__":
    unittest.main()
