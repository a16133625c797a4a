"""The wiring rules of build.py that need no simulation."""

import pathlib
import unittest

from mns_drake.diagram.build import BuildMnsDiagram
from mns_drake.diagram.drawings import wires as diagram_wires
from mns_drake.diagram.phase_types import untrained
from mns_drake.perception.seen_through import feature_views, stsa_tests
from mns_drake.pipeline.simulation import phase_schedule
from mns_drake.scenario import (
    ImageRotation,
    Perspective,
    Recall,
    Scenario,
    ScenarioError,
    load_scenario,
)

TINY = pathlib.Path(__file__).parent / "sweeps" / "tiny.yaml"


class TestFeatureViews(unittest.TestCase):
    def test_an_untrained_view_is_seen_through_the_nearest_trained(self):
        s = Scenario(perspectives=[
            Perspective(name="v1", azimuth_deg=45.0),
            Perspective(name="v2", azimuth_deg=180.0),
            Perspective(name="u1", azimuth_deg=60.0, trained=False),
            Perspective(name="u2", azimuth_deg=-160.0, trained=False),
            Perspective(name="u3", azimuth_deg=10.0, elevation_deg=0.0,
                        trained=False),
            ImageRotation(name="r1", roll_deg=90.0),
            ImageRotation(name="r2", roll_deg=80.0, trained=False)])
        self.assertEqual(feature_views(s), {
            "v0": "v0", "v1": "v1", "v2": "v2", "u1": "v1", "u2": "v2",
            "u3": "v0", "r1": "r1", "r2": "r1"})

    def test_recall_tests_follow_only_whether_the_channel_is_its_own(self):
        s = load_scenario()
        def as_tuples(tests):
            return {v: (t["end_vigilance"], t["path_vigilance"],
                        t.get("retry")) for v, t in tests.items()}

        own, path, retry = (0.95,), 0.72, ((0.95, 0.85), 0.9)
        another = ((0.85, (0.85, 0.75)), 0.65, None)
        # One family: a camera read through its own channel gets the own
        # tests, any other (past the first end test, one end frame only
        # may pass the looser one alone) the other's, whatever its pose.
        routes = {"v0": "v0", "v1": "v1", "v2": "v2", "v6": "v1",
                  "v7": "v1", "v10": "v4", "v11": "v6"}
        tests = as_tuples(stsa_tests(s, routes))
        for view in ("v0", "v1", "v2"):
            self.assertEqual(tests[view], (own, path, retry), view)
        for view in ("v6", "v7", "v10", "v11"):
            self.assertEqual(tests[view], another, view)
        both = load_scenario(overrides=(
            "{stsa: {new_direction_loose_ends: 2}}"))
        tests = as_tuples(stsa_tests(both, routes))
        self.assertEqual(tests["v7"], ((0.85, 0.75), 0.65, None))
        before = load_scenario([pathlib.Path(__file__).parents[1] /
                                "scenarios" / "ablation_recall_tests.yaml"])
        tests = as_tuples(stsa_tests(before, routes))
        self.assertEqual(tests["v7"], ((0.85,), None, None))
        self.assertEqual(tests["v1"], ((0.85,), None, None))
        # A scenario file that still sets a retired test is refused by
        # name; a model file that holds one loads without it.
        with self.assertRaisesRegex(ScenarioError, "stsa.rolled_view_as_own"):
            load_scenario(overrides="{stsa: {rolled_view_as_own: true}}")
        old = load_scenario(base=("model", "stsa: {rolled_view_as_own: "
                                  "true, same_direction_tolerant_end_"
                                  "vigilance: 0.9}\n"))
        self.assertEqual(old.stsa, Scenario().stsa)
        # The visual memory's streams carry them.
        mns = BuildMnsDiagram(scenario=s, schedule=phase_schedule(
            s, "recall"), phase="recall", learned=untrained(s))
        streams = {st.name: st for st in mns.stsa.streams}
        self.assertEqual(streams["v8"].end_vigilance, (0.85, (0.85, 0.75)))
        self.assertEqual(streams["v1"].path_vigilance, 0.72)
        self.assertEqual(streams["v1"].retry, retry)
        # What a trained camera's own classes answer is checked by its
        # view-tolerant ones (a camera without them has nothing to check).
        self.assertEqual(streams["v1"].fallback_check_vigilance, 0.8)
        # PF tests the path of what the self view and its noisy copies
        # recall.
        self.assertEqual({st.path_vigilance for st in mns.pf.streams},
                         {0.8})
        self.assertIsNone(stsa_tests(before, feature_views(before))["v1"][
            "fallback_check_vigilance"])

    def test_noise_streams(self):
        s = Scenario(recall=Recall(salt_pepper=[0.0, 0.25],
                                   denoise_median=5))
        self.assertEqual(s.noise_streams(), {
            "v0_sp00_median5": (0.0, 5), "v0_sp25": (0.25, 0),
            "v0_sp25_median5": (0.25, 5)})


class TestViewTolerantFeatures(unittest.TestCase):
    def test_fewer_view_tolerant_features_flow_to_their_stream(self):
        # viewpoint_variety.n_components: a trained perspective's STSp
        # learns 6 view-tolerant features beside its 16 own, and STSa's
        # view-tolerant stream reads 6 (the wiring would refuse a
        # mismatch).
        scenario = load_scenario([str(TINY)], overrides=(
            "{viewpoint_variety: {azimuth_deg: 10.0, n_components: 6}}"))
        babbling = BuildMnsDiagram(
            scenario=scenario, phase="babbling",
            schedule=phase_schedule(scenario, "babbling"))
        stsp = babbling.stsp["v1"]
        self.assertEqual(stsp.GetOutputPort("slow_features").size(), 16)
        self.assertEqual(
            stsp.GetOutputPort("tolerant_slow_features").size(), 6)
        # untrained() builds what babbling leaves: v1 with 6 of them.
        learned = untrained(scenario)
        self.assertEqual(learned.stsp["v1"].tolerant_model.n_components, 6)
        self.assertIsNone(learned.stsp["v0"].tolerant_model)
        association = BuildMnsDiagram(
            scenario=scenario, phase="association", learned=learned,
            schedule=phase_schedule(scenario, "association"))
        stsa = association.brain.GetSubsystemByName("stsa")
        self.assertEqual(stsa.GetInputPort("slow_features_v1").size(), 16)
        self.assertEqual(
            stsa.GetInputPort("slow_features_v1_tolerant").size(), 6)
        state = stsa.state(stsa.CreateDefaultContext())
        self.assertEqual(state.rings["v1_tolerant"].shape[1], 6)
        self.assertEqual(state.rings["v1"].shape[1], 16)

    def test_moving_cameras_in_the_association_teach_the_tolerant_classes(
            self):
        # viewpoint_variety.phases with "association": STSa's view-tolerant
        # classes memorize the moving camera, its own classes the view's
        # own camera, both over the fixed camera's segments.
        scenario = load_scenario([str(TINY)], overrides=(
            "{viewpoint_variety: {azimuth_deg: 10.0, "
            "phases: [babbling, association]}}"))
        mns = BuildMnsDiagram(
            scenario=scenario, phase="association",
            learned=untrained(scenario),
            schedule=phase_schedule(scenario, "association"))
        wires = diagram_wires(mns.diagram)
        self.assertEqual(wires["stsa", "slow_features_v1"],
                         ("stsp_v1", "slow_features"))
        self.assertEqual(wires["stsa", "slow_features_v1_tolerant"],
                         ("stsp_v1_moving", "tolerant_slow_features"))
        for stream in ("v1", "v1_tolerant"):
            self.assertEqual(wires["stsa", f"segment_{stream}"],
                             ("stsp_v1", "last_segment"))


class TestBodyPartsFromDepth(unittest.TestCase):
    def wires(self, scenario, phase):
        mns = BuildMnsDiagram(scenario=scenario, phase=phase,
                              learned=untrained(scenario),
                              schedule=phase_schedule(scenario, phase))
        return diagram_wires(mns.diagram)

    def test_no_label_image_is_read_after_babbling(self):
        scenario = load_scenario()
        for phase in ("association", "recall"):
            wires = self.wires(scenario, phase)
            self.assertFalse([w for w in wires.values()
                              if w[1] == "label_image"], phase)
        # Every view-tolerant channel reads its camera's depth instead.
        recall = self.wires(scenario, "recall")
        for p in scenario.perspectives:
            self.assertEqual(recall[f"stsp_{p.name}", "depth_image"],
                             (f"camera_{p.name}", "depth_image_32f"))

    def test_babbling_learns_the_detector_from_the_moving_camera(self):
        wires = self.wires(load_scenario(), "babbling")
        self.assertEqual(wires["stsp_v1", "learning_depth_image"],
                         ("camera_v1_moving", "depth_image_32f"))
        self.assertEqual(wires["stsp_v1", "learning_label_image"],
                         ("camera_v1_moving", "label_image"))

    def test_the_oracle_reads_label_images(self):
        scenario = load_scenario(
            [pathlib.Path(__file__).parents[1] / "scenarios" /
             "ablation_label_parts.yaml"])
        recall = self.wires(scenario, "recall")
        self.assertEqual(recall["stsp_v7", "label_image"],
                         ("camera_v7", "label_image"))
        self.assertNotIn(("stsp_v7", "depth_image"), recall)


class TestNoisyStreams(unittest.TestCase):
    def test_each_noisy_stream_is_cut_by_its_own_stsp(self):
        scenario = load_scenario([str(TINY)], overrides=(
            "{recall: {salt_pepper: [0.0, 0.2], "
            "denoise_change_half_width: 2}}"))
        learned = untrained(scenario)
        mns = BuildMnsDiagram(scenario=scenario, phase="recall",
                              learned=learned,
                              schedule=phase_schedule(scenario, "recall"))
        # (PF input) -> (system, output) it reads.
        wires = diagram_wires(mns.diagram)
        streams = scenario.noise_streams()
        self.assertEqual(set(streams), {"v0_sp00_median3", "v0_sp20",
                                        "v0_sp20_median3"})
        for name, (_density, median) in streams.items():
            self.assertEqual(wires["pf", f"segment_{name}"],
                             (f"stsp_{name}", "last_segment"))
            self.assertEqual(wires["pf", f"slow_features_{name}"],
                             (f"stsp_{name}", "slow_features"))
            # The diagnostic beside it: its features, the clean cuts.
            self.assertEqual(wires["pf", f"segment_{name}_clean_cut"],
                             ("stsp_v0", "last_segment"))
            self.assertEqual(wires["pf", f"slow_features_{name}_clean_cut"],
                             (f"stsp_{name}", "slow_features"))
            channel = mns.stsp[name].channel(
                mns.stsp[name].GetMyContextFromRoot(
                    mns.diagram.CreateDefaultContext()))
            # Denoised: the change over 2 h frames; every stream takes its
            # own noise floor off.
            self.assertEqual(channel.change_half_width, 2 if median else 0)
            self.assertEqual(channel.segmenter_.noise_floor_factor,
                             scenario.stsp.noise_floor_factor)


class TestBrain(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        scenario = load_scenario()
        cls.mns = BuildMnsDiagram(scenario=scenario, phase="recall",
                                  learned=untrained(scenario),
                                  schedule=phase_schedule(scenario, "recall"))

    def test_the_whole_is_scene_commands_brain_and_logging(self):
        mns = self.mns
        self.assertEqual([s.get_name() for s in mns.diagram.GetSystems()],
                         ["motor_babbling", "scene", "brain", "logging"])
        scene = {type(s).__name__ for s in mns.scene.diagram.GetSystems()}
        self.assertLessEqual({"SceneGraph", "RgbdSensor", "SaltPepperNoise",
                              "ForegroundShare"}, scene)
        self.assertFalse(scene & {"STSp", "F5", "VectorLogSink"})
        logging = mns.diagram.GetSubsystemByName("logging")
        self.assertEqual({type(s).__name__ for s in logging.GetSystems()},
                         {"Multiplexer", "VectorLogSink"})
        # The scene's outputs are what the brain reads, by the names it
        # reads them (no label image: the detectors read depth), and the
        # logged signals; the logging's inputs are named for the signals.
        whole = diagram_wires(mns.diagram)
        self.assertEqual(whole["signals every 0.0333 s", "u0"][0],
                         "observer_q_sensed")
        outputs = {mns.scene.diagram.get_output_port(i).get_name()
                   for i in range(mns.scene.diagram.num_output_ports())}
        brain = {mns.brain.get_input_port(i).get_name()
                 for i in range(mns.brain.num_input_ports())}
        self.assertLessEqual(brain, outputs)
        self.assertLessEqual({"v7.rgba_image", "v7.depth_image",
                              "observer.q_sensed", "v0_sp10.rgba_image",
                              "geometry_query"}, outputs)
        self.assertFalse([name for name in outputs if "label" in name])
        inputs = {logging.get_input_port(i).get_name()
                  for i in range(logging.num_input_ports())}
        self.assertIn("pf.recall_v0", inputs)

    def test_the_brain_holds_the_areas_and_their_pathways_alone(self):
        mns = self.mns
        kinds = {type(s).__name__ for s in mns.brain.GetSystems()}
        self.assertEqual(kinds, {"STSp", "F5", "PF", "STSa", "AIP"})
        self.assertIn("brain", [s.get_name()
                                for s in mns.diagram.GetSystems()])
        # The paper's pathways, wired inside it: STSp -> PF -> F5 and
        # STSp -> STSa -> AIP; the scene enters through named inputs.
        inside = diagram_wires(mns.brain)
        self.assertEqual(inside["pf", "slow_features_v0"],
                         ("stsp_v0", "slow_features"))
        self.assertEqual(inside["f5", "recalled_class"], ("pf", "recall_v0"))
        self.assertEqual(inside["stsa", "slow_features_v1"],
                         ("stsp_v1", "slow_features"))
        self.assertEqual(inside["aip", "unit_v7"], ("stsa", "recall_v7"))
        inputs = {mns.brain.get_input_port(i).get_name()
                  for i in range(mns.brain.num_input_ports())}
        self.assertLessEqual({"v0.rgba_image", "v7.depth_image",
                              "observer.q_sensed"}, inputs)
        whole = diagram_wires(mns.diagram)
        self.assertEqual(whole["stsp_v7", "depth_image"],
                         ("camera_v7", "depth_image_32f"))
        self.assertEqual(whole["observer_command", "u"],
                         ("f5", "desired_state"))


if __name__ == "__main__":
    unittest.main()
