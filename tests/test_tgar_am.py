"""TGAR-AM: memory layer, association layer, auto- and hetero-recall."""

import copy
import pickle
import unittest

import numpy as np

from mns_drake.learning.tgar_am import FAILED, TGARAM


def sequence(start, end, n, noise=0.0, rng=None):
    s = np.linspace(0, 1, n)[:, None]
    V = np.asarray(start) + s * (np.asarray(end) - np.asarray(start))
    return V + (rng.normal(0, noise, V.shape) if noise else 0)


class TestTGARAM(unittest.TestCase):
    def setUp(self):
        self.rng = np.random.default_rng(0)
        self.am = TGARAM(covariance_floor=1e-3)
        # Two visual classes that share poses in opposite orders, one apart.
        self.up = ([0, 0, 0], [2, 2, 0])
        self.side = ([0, 0, 0], [0, -2, 2])
        for _ in range(3):
            self.am.memorize(sequence(*self.up, 40, 0.01, self.rng), "up")
            self.am.memorize(sequence(*self.up[::-1], 40, 0.01, self.rng),
                             "down")
            self.am.memorize(sequence(*self.side, 40, 0.01, self.rng), "side")
        for key, response in (("up", "RAISE"), ("down", "LOWER"),
                              ("side", "SIDE"), ("up", "RAISE")):
            self.am.associate(key, response)

    def test_auto_recall_tells_a_raise_from_its_lower(self):
        self.assertEqual(self.am.recall_auto(sequence(*self.up, 55))[0], "up")
        self.assertEqual(self.am.recall_auto(
            sequence(*self.up[::-1], 30))[0], "down")
        self.assertEqual(self.am.recall_auto(sequence(*self.side, 45))[0],
                         "side")

    def test_unknown_sequence_fails_explicitly(self):
        label, score = self.am.recall_auto(sequence([5, 5, 5], [7, 3, 5], 40))
        self.assertIs(label, FAILED)
        self.assertLess(score, self.am.recall_match)
        self.assertIs(TGARAM().recall_auto(np.zeros((5, 3)))[0], FAILED)

    def test_recall_among_some_labels_and_of_a_beginning(self):
        # Restricted to the others, a raise is not recalled as itself.
        self.assertNotEqual(self.am.recall_auto(
            sequence(*self.up, 50), labels=["down", "side"])[0], "up")
        # The first third of a raise: no end state is reached, so only the
        # partial reading recalls it.
        head = sequence(*self.up, 60)[:20]
        self.assertEqual(self.am.recall_auto(head, partial=True)[0], "up")
        self.assertIsNot(self.am.recall_auto(head)[0], "up")

    def test_end_vigilance_sets_how_far_the_ends_may_be(self):
        # The end 0.4 off the learned one: d_Y^2 = 0.16 / 0.3 = 0.53, past
        # the vigilance test at 0.85 (0.33), within one at 0.5 (1.39).
        off = sequence(self.up[0], [2.4, 2, 0], 40)
        self.assertIs(self.am.recall_auto(off)[0], FAILED)
        self.assertEqual(self.am.recall_auto(off, end_vigilance=0.5)[0], "up")
        # A clean raise passes a stricter test; at 0.99 its ends are too
        # far from the states' means (learned from noisy raises).
        clean = sequence(*self.up, 40)
        self.assertEqual(self.am.recall_auto(clean, end_vigilance=0.95)[0],
                         "up")
        self.assertIs(self.am.recall_auto(clean, end_vigilance=0.99)[0],
                      FAILED)

    def test_a_pair_of_end_vigilances_lets_one_end_only_be_loose(self):
        # One end 0.4 off (d_Y^2 0.53), the other clean: within (0.85 at
        # one end, 0.5 at the other), as within 0.5 at both.
        one_off = sequence(self.up[0], [2.4, 2, 0], 40)
        for rho in ((0.85, 0.5), (0.5, 0.85)):
            self.assertEqual(self.am.recall_auto(
                one_off, end_vigilance=rho)[0], "up")
        # Both ends 0.4 off pass 0.5 at both, not the pair.
        both_off = sequence([-0.4, 0, 0], [2.4, 2, 0], 40)
        self.assertEqual(self.am.recall_auto(both_off, end_vigilance=0.5)[0],
                         "up")
        self.assertIs(self.am.recall_auto(
            both_off, end_vigilance=(0.85, 0.5))[0], FAILED)
        # The pair's looser test still holds at the other end.
        self.assertIs(self.am.recall_auto(
            one_off, end_vigilance=(0.85, 0.7))[0], FAILED)

    def test_path_vigilance_refuses_a_middle_that_does_not_match(self):
        # The ends of a raise, bowed 0.3 out of its plane in the middle:
        # mean d_Y^2 = 0.045 / 0.3 = 0.15, exp(-0.075) = 0.93.
        am = TGARAM(covariance_floor=1e-3, recall_match=1e-9)
        for _ in range(3):
            am.memorize(sequence(*self.up, 40, 0.01, self.rng), "up")
        bowed = sequence(*self.up, 40)
        bowed[:, 2] += 0.3 * np.sin(np.linspace(0, np.pi, 40))
        self.assertEqual(am.recall_auto(bowed)[0], "up")
        self.assertEqual(am.recall_auto(bowed, path_vigilance=0.9)[0], "up")
        self.assertIs(am.recall_auto(bowed, path_vigilance=0.97)[0], FAILED)
        self.assertEqual(am.recall_auto(sequence(*self.up, 40),
                                        path_vigilance=0.97)[0], "up")

    def test_vigilance_per_feature_is_the_vigilance_to_the_power_n_over_m(
            self):
        # Stated for 3 features, every vigilance on a 6-feature class is
        # its square: the memory's (the nodes it grows), the end and path
        # tests; the resonance is reported as its square root.
        per_feature = TGARAM(covariance_floor=1e-3, vigilance_features=3)
        squared = TGARAM(covariance_floor=1e-3, vigilance=0.85 ** 2,
                         recall_match=0.3 ** 2)
        plain = TGARAM(covariance_floor=1e-3)
        for _ in range(3):
            V = sequence(*self.up, 40, 0.01, self.rng)
            W = np.hstack([V, sequence(*self.side, 40, 0.01, self.rng)])
            plain.memorize(V, "up3")
            for am in (per_feature, squared):
                am.memorize(V, "up3")
                am.memorize(W, "up6")
        self.assertEqual(per_feature.memory_["up6"].vigilance, 0.85 ** 2)
        self.assertEqual(per_feature.memory_["up3"].vigilance, 0.85)
        np.testing.assert_array_equal(
            per_feature.memory_["up6"].map_.means_,
            squared.memory_["up6"].map_.means_)
        off = np.hstack([sequence(self.up[0], [2.4, 2, 0], 40),
                         sequence(*self.side, 40)])
        bowed = np.hstack([sequence(*self.up, 40), sequence(*self.side, 40)])
        bowed[:, 2] += 0.3 * np.sin(np.linspace(0, np.pi, 40))
        verdicts = set()
        for V, tests in ((off, {}), (off, {"end_vigilance": 0.5}),
                         (off, {"end_vigilance": (0.85, 0.5)}),
                         (bowed, {"path_vigilance": 0.9}),
                         (bowed, {"path_vigilance": 0.97})):
            label, score = per_feature.recall_auto(V, labels=["up6"],
                                                   **tests)
            squared_tests = {k: np.square(v) if isinstance(v, float)
                             else tuple(np.square(v))
                             for k, v in tests.items()}
            label2, score2 = squared.recall_auto(V, labels=["up6"],
                                                 **squared_tests)
            self.assertEqual(label, label2, tests)
            self.assertAlmostEqual(score, np.sqrt(score2), places=9)
            verdicts.add(label is FAILED)
        # The cases tell both ways.
        self.assertEqual(verdicts, {True, False})
        # On 3 features nothing changes.
        for V, rho in ((off[:, :3], 0.5), (sequence(*self.up, 40), 0.95)):
            self.assertEqual(
                per_feature.recall_auto(V, labels=["up3"], end_vigilance=rho),
                plain.recall_auto(V, end_vigilance=rho))

    def test_hetero_recall(self):
        self.assertEqual(self.am.recall_hetero("up"), "RAISE")
        self.assertEqual(self.am.recall_hetero("down"), "LOWER")
        self.assertIs(self.am.recall_hetero("nothing"), FAILED)

    def test_a_new_label_leaves_the_others_untouched(self):
        before = copy.deepcopy(self.am.memory_)
        self.am.memorize(sequence([1, 1, 1], [3, 0, 1], 40), "new")
        for label, model in before.items():
            np.testing.assert_array_equal(self.am.memory_[label].map_.means_,
                                          model.map_.means_)
            np.testing.assert_array_equal(self.am.memory_[label].transmat_,
                                          model.transmat_)
        self.assertEqual(self.am.recall_auto(sequence([1, 1, 1], [3, 0, 1],
                                                      35))[0], "new")

    def test_rememorize_replaces_one_label_only(self):
        before = copy.deepcopy(self.am.memory_)
        halves = [sequence(*self.side, 40)[:20], sequence(*self.side, 40)]
        self.am.rememorize("side", halves[1:])
        self.assertEqual(self.am.memory_["side"].n_sequences_, 1)
        for label in ("up", "down"):
            np.testing.assert_array_equal(self.am.memory_[label].transmat_,
                                          before[label].transmat_)
        # A bad sequence: one clear error, the label's memory kept.
        kept = copy.deepcopy(self.am.memory_["side"])
        with self.assertRaisesRegex(ValueError, "rememorize"):
            self.am.rememorize("side", [halves[0], np.full((5, 3), np.nan)])
        np.testing.assert_array_equal(self.am.memory_["side"].map_.means_,
                                      kept.map_.means_)

    def test_a_sharing_copy_learns_as_a_deep_copy_and_leaves_it_alone(self):
        before = pickle.dumps(self.am)
        shared, deep = self.am.sharing_copy("up"), copy.deepcopy(self.am)
        for memory in (shared, deep):
            memory.memorize(sequence(*self.up, 30, 0.01,
                                     np.random.default_rng(1)), "up")
            memory.associate("up", "LOWER")
            memory.memorize(sequence(*self.side, 30), "new")
        self.assertEqual(pickle.dumps(shared), pickle.dumps(deep))
        self.assertEqual(pickle.dumps(self.am), before)
        # What it did not learn, it shares.
        self.assertIs(shared.memory_["down"], self.am.memory_["down"])


if __name__ == "__main__":
    unittest.main()


class TestProperties(unittest.TestCase):
    from hypothesis import given, settings
    from hypothesis import strategies as st
    from hypothesis.extra.numpy import arrays

    @settings(max_examples=30, deadline=None)
    @given(arrays(np.float64, st.tuples(st.integers(2, 20), st.just(4)),
                  elements=st.floats(-10, 10)),
           st.floats(0.05, 0.99))
    def test_random_finite_input_keeps_memory_valid(self, V, vigilance):
        am = TGARAM(vigilance=vigilance)
        am.memorize(V, "a")
        am.memorize(V[::-1], "b")
        for model in am.memory_.values():
            for C in model.map_.covariances_:
                self.assertGreater(np.linalg.eigvalsh(C).min(), 0)
            np.testing.assert_allclose(model.transmat_.sum(axis=1), 1.0,
                                       atol=1e-9)
        label, score = am.recall_auto(V)
        self.assertTrue(np.isfinite(score))
        self.assertGreaterEqual(score, 0.0)
        self.assertLessEqual(score, 1.0 + 1e-9)
        # An answer is a sub-network that reached the recall match, and
        # the best: no other resonates more.
        self.assertEqual(label is FAILED, score < am.recall_match)
        if label is not FAILED:
            for other in am.memory_:
                _, alone = am.recall_auto(V, labels=[other])
                self.assertLessEqual(alone, score + 1e-9, other)
