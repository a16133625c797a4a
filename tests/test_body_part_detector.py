"""The body-part detector learned from one's own body (depth only)."""

import copy
import dataclasses
import pathlib
import tempfile
import unittest

import numpy as np
from sklearn.ensemble import RandomForestClassifier

from mns_drake.areas.stsp import make_varied_channel, part_targets
from mns_drake.learning.body_part_detector import (
    BodyPartDetector,
    _forest_votes,
    _probes,
    _tree_arrays,
    demonstrator_band,
)
from mns_drake.perception.body_parts import (
    PARTS,
    body_part_vector,
    centred_vector,
    detected_centroids,
    part_centroids,
)
from mns_drake.persistence import load_model, save_model
from mns_drake.robot.sector_renders import render_sector
from mns_drake.scenario import load_scenario


class TestBodyPartDetector(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        renders = render_sector()
        cls.frames = {"train": renders.fit, "test": renders.test}
        cls.part_labels = renders.part_labels
        cls.targets = part_targets(renders.part_labels,
                                   renders.body_labels)
        cls.detector = BodyPartDetector(random_state=3)
        for depth, labels in cls.frames["train"]:
            cls.detector.partial_fit(depth, cls.targets[
                labels.astype(np.int16).view(np.uint16)])
        cls.detector.fit()

    def test_finds_parts_from_a_view_it_never_learned(self):
        pixels, errors = [], []
        for depth, labels in self.frames["test"]:
            part_map = self.detector.part_map(depth)
            truth = self.targets[labels.astype(np.int16).view(np.uint16)]
            on = part_map >= 0
            pixels.append(np.mean(part_map[on] == np.where(
                truth[on] < 0, len(PARTS), truth[on])))
            seen = detected_centroids(part_map,
                                      self.detector.min_part_pixels)
            errors.append(np.median(np.hypot(*(
                seen - part_centroids(labels, self.part_labels)).T)))
        self.assertGreater(np.mean(pixels), 0.85)
        self.assertLess(np.median(errors), 4.0)

    def test_body_part_vector_close_to_the_label_images(self):
        gaps = [np.linalg.norm(
            centred_vector(detected_centroids(self.detector.part_map(d), 2))
            - body_part_vector(labels, self.part_labels))
            for d, labels in self.frames["test"]]
        truths = [body_part_vector(labels, self.part_labels)
                  for _, labels in self.frames["test"]]
        spread = np.median([np.linalg.norm(a - b) for i, a in
                            enumerate(truths) for b in truths[:i]])
        # Well under how far apart the poses' own vectors lie.
        self.assertLess(np.median(gaps), 0.3 * spread)

    def test_walk_reads_what_scikit_learn_predicts(self):
        # The trees walked on features read where a node asks for them
        # give the votes scikit-learn's forest gives on every feature.
        det = self.detector
        depth = self.frames["train"][0][0].astype(np.float32)
        band = demonstrator_band(depth, det.band_m)
        rows, cols = np.nonzero(band[0])
        X = det.features(depth, rows, cols, band)
        truth = self.targets[self.frames["train"][0][1].astype(np.int16)
                             .view(np.uint16)][rows, cols]
        y = np.where(truth < 0, len(PARTS), truth)
        forest = RandomForestClassifier(n_estimators=3, max_depth=8,
                                        random_state=0).fit(X, y)
        trees = _tree_arrays(forest, len(PARTS) + 1)
        votes = _forest_votes(
            *_probes(depth, rows, cols, band), det.offsets_, trees["left"],
            trees["right"], trees["feature"], trees["threshold"],
            trees["value"].astype(np.float32))
        expected = np.zeros_like(votes)
        expected[:, forest.classes_] = 3 * forest.predict_proba(X)
        np.testing.assert_allclose(votes, expected, atol=3e-3)
        self.assertGreater(len(np.unique(forest.apply(X))), 10)

    def test_a_finer_grid_reads_more_pixels_of_the_same_parts(self):
        depth = self.frames["test"][0][0]
        coarse = self.detector.predict(depth)
        fine = copy.copy(self.detector)
        fine.stride = 2
        rows, cols, parts = fine.predict(depth)
        self.assertGreater(len(rows), 3 * len(coarse[0]))
        on_coarse = (rows % 4 == 0) & (cols % 4 == 0)
        np.testing.assert_array_equal(parts[on_coarse], coarse[2])

    def test_a_channel_reads_at_the_scenarios_stride(self):
        scenario = load_scenario([])
        self.assertEqual(
            scenario.viewpoint_variety.detector_pixel_stride, 2)
        variety = dataclasses.replace(scenario.viewpoint_variety,
                                      detector_pixel_stride=3,
                                      detector_frame_stride=7)
        channel = make_varied_channel(scenario.stsp, variety, seed=1)
        self.assertEqual(channel.part_detector.stride, 3)
        # ... and learns from the frames the scenario says.
        self.assertEqual(channel.part_detector.frame_stride, 7)
        channel.n_frames_ = 14
        self.assertTrue(channel.parts_due())
        channel.n_frames_ = 15
        self.assertFalse(channel.parts_due())

    def test_an_untrained_forest_finds_nothing_by_chance(self):
        # Targets drawn at random: the forest cannot learn the parts, and
        # the bar above fails.
        rng = np.random.default_rng(0)
        noise = BodyPartDetector(random_state=3)
        for depth, labels in self.frames["train"]:
            noise.partial_fit(depth, rng.integers(
                0, len(PARTS) + 1, labels.shape))
        noise.fit()
        depth, labels = self.frames["test"][0]
        part_map = noise.part_map(depth)
        truth = self.targets[labels.astype(np.int16).view(np.uint16)]
        on = part_map >= 0
        self.assertLess(np.mean(part_map[on] == np.where(
            truth[on] < 0, len(PARTS), truth[on])), 0.5)

    def test_saved_and_loaded(self):
        from mns_drake.areas.stsp import make_channel
        channel = make_channel(load_scenario([]).stsp)
        channel.part_detector = self.detector
        with tempfile.TemporaryDirectory() as tmp:
            path = pathlib.Path(tmp) / "model.npz"
            save_model(path, scenario_yaml="random_seed: 0\n",
                       learned={"stsp": {"v1": channel}})
            learned, _ = load_model(path)
        depth, _ = self.frames["test"][2]
        np.testing.assert_array_equal(
            learned["stsp"]["v1"].detect_parts(depth),
            self.detector.part_map(depth))

    def test_bad_input(self):
        with self.assertRaisesRegex(ValueError, "differ in shape"):
            BodyPartDetector().partial_fit(np.ones((4, 4)), np.ones((4, 5)))
        with self.assertRaisesRegex(ValueError, "not been fitted"):
            BodyPartDetector().predict(np.ones((4, 4)))


if __name__ == "__main__":
    unittest.main()
