"""TGARM, the scaled HMM against hmmlearn, TGAR-HMM and motor classes."""

import unittest
import warnings

import numpy as np
from hmmlearn.hmm import GaussianHMM
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from mns_drake.learning.fixed_hmm import FixedHMM
from mns_drake.learning.hmm import baum_welch_step, forward_backward, viterbi
from mns_drake.learning.motor_classes import MotorClasses
from mns_drake.learning.tgar_hmm import TGARHMM
from mns_drake.learning.tgarm import TGARM
from mns_drake.outputs.scoring.metrics import aligned_rms
from mns_drake.robot.actions import LABELS, make_action, min_jerk
from mns_drake.robot.darwin_op import ARM_INDICES


def demonstration(label, n_frames, rng=None, noise=0.0):
    """A primitive's arm joint angles over n_frames (minimum jerk)."""
    a = make_action(label)
    s, _ = min_jerk(np.linspace(0, 1, n_frames))
    q = a.q_start + s[:, None] * (a.q_end - a.q_start)
    q = q[:, ARM_INDICES]
    if noise:
        q = q + rng.normal(0, noise, q.shape)
    return q


def log_gauss(O, means, covars):
    out = np.zeros((len(O), len(means)))
    for j, (m, C) in enumerate(zip(means, covars)):
        L = np.linalg.cholesky(C)
        y = np.linalg.solve(L, (O - m).T)
        out[:, j] = (-0.5 * np.sum(y * y, axis=0) - np.log(np.diag(L)).sum()
                     - 0.5 * len(m) * np.log(2 * np.pi))
    return out


class TestScaledHMMAgainstHmmlearn(unittest.TestCase):
    def setUp(self):
        rng = np.random.default_rng(3)
        self.n, self.d = 4, 2
        self.means = rng.normal(0, 2, (self.n, self.d))
        self.covars = np.array([np.eye(self.d) * v for v in (0.5, 1, 1.5, 2)])
        self.pi = np.array([0.7, 0.1, 0.1, 0.1])
        A = np.triu(rng.uniform(0.1, 1, (self.n, self.n)))
        self.A = A / A.sum(axis=1, keepdims=True)
        self.O = rng.normal(0, 2, (300, self.d))   # long: needs scaling

    def reference(self):
        model = GaussianHMM(n_components=self.n, covariance_type="full",
                            init_params="", params="st", n_iter=1)
        model.startprob_, model.transmat_ = self.pi, self.A
        model.means_, model.covars_ = self.means, self.covars
        return model

    def test_forward_log_likelihood(self):
        log_b = log_gauss(self.O, self.means, self.covars)
        ours = forward_backward(log_b, self.pi, self.A).log_likelihood
        theirs = self.reference().score(self.O)
        self.assertAlmostEqual(ours / theirs, 1.0, delta=1e-6)

    def test_one_baum_welch_step(self):
        log_b = log_gauss(self.O, self.means, self.covars)
        pi, A, _ = baum_welch_step(log_b, self.pi, self.A)
        model = self.reference().fit(self.O)
        np.testing.assert_allclose(pi, model.startprob_, rtol=1e-6,
                                   atol=1e-12)
        np.testing.assert_allclose(A, model.transmat_, rtol=1e-6, atol=1e-12)

    def test_viterbi(self):
        log_b = log_gauss(self.O, self.means, self.covars)
        with np.errstate(divide="ignore"):
            path, logp = viterbi(log_b, np.log(self.pi), np.log(self.A))
        ref_logp, ref_path = self.reference().decode(self.O,
                                                     algorithm="viterbi")
        np.testing.assert_array_equal(path, ref_path)
        self.assertAlmostEqual(logp / ref_logp, 1.0, delta=1e-9)

    def test_a_beta_that_would_overflow_gives_no_path_not_nan(self):
        # State 1 is reached at t = 0 with a denormal alpha (b = e^-722):
        # the scaled beta divides by a scale of 1e-167 and overflows.
        log_b = np.array([[0.0, -721.555], [-384.614, 0.0],
                          [-1176.808, -227.531]])
        A = np.array([[1.0, 0.0], [0.998, 0.002]])
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            post = forward_backward(log_b, np.array([0.5, 0.5]), A)
            pi, A_new, _ = baum_welch_step(log_b, np.array([0.5, 0.5]), A)
        self.assertEqual(post.log_likelihood, -np.inf)
        self.assertTrue(np.all(np.isfinite(post.gamma)))
        np.testing.assert_array_equal(A_new, A)


class TestTGARM(unittest.TestCase):
    def test_new_node_starts_at_the_observation_with_covariance_Y(self):
        m = TGARM(vigilance=0.85, initial_covariance=0.3)
        m.learn_one([0.0, 1.0])
        np.testing.assert_array_equal(m.means_[0], [0, 1])
        np.testing.assert_array_equal(m.covariances_[0], 0.3 * np.eye(2))
        self.assertEqual(m.counts_[0], 1)

    def test_vigilance_decides_resonance_or_a_new_node(self):
        m = TGARM(vigilance=0.85, initial_covariance=1.0)
        m.learn_one([0.0])
        # exp(-d^2 / 2) >= 0.85 <=> d <= 0.570: resonates.
        self.assertEqual(m.learn_one([0.5]), 0)
        self.assertEqual(m.n_nodes_, 1)
        self.assertEqual(m.learn_one([3.0]), 1)     # fails: a new node
        self.assertEqual(m.edges_[0, 1], 1)          # edge prev -> winner

    def test_search_moves_to_the_next_best_node_on_reset(self):
        m = TGARM(vigilance=0.5, initial_covariance=1.0)
        m.learn_one([0.0])
        m.learn_one([3.0])
        m.covariances_[0] = np.eye(1) * 100.0       # wide: likelier... no
        m.cholesky_[0] = np.linalg.cholesky(m.covariances_[0])
        # Node 0 is wide (low density); node 1 is narrow but near: it has
        # the higher likelihood at 2.0 and passes vigilance.
        self.assertEqual(m.learn_one([2.0]), 1)

    def test_held_pose_does_not_collapse_a_node(self):
        m = TGARM(vigilance=0.85, initial_covariance=0.3,
                  covariance_floor=1e-3)
        for _ in range(500):
            m.learn_one([0.2, -0.1])
        self.assertGreaterEqual(np.linalg.eigvalsh(m.covariances_[0]).min(),
                                1e-3 - 1e-12)

    def test_higher_vigilance_gives_more_nodes(self):
        O = demonstration("RAR180", 60)
        counts = [TGARM(vigilance=v).partial_fit(O).n_nodes_
                  for v in (0.5, 0.85, 0.95)]
        self.assertLess(counts[0], counts[1])
        self.assertLess(counts[1], counts[2])

    def test_rejects_non_finite_and_keeps_its_state(self):
        m = TGARM()
        m.partial_fit(demonstration("RAR90", 30))
        means = m.means_.copy()
        bad = demonstration("RAR180", 30)
        bad[10, 2] = np.nan
        with self.assertRaises(ValueError):
            m.partial_fit(bad)
        np.testing.assert_array_equal(m.means_, means)


class TestTGARHMM(unittest.TestCase):
    def test_regenerated_primitive_within_0_05_rad(self):
        rng = np.random.default_rng(0)
        for label in ("RAR180", "RBAF", "LLAF90"):
            model = TGARHMM(covariance_floor=1e-3)
            demos = [demonstration(label, n, rng, 0.003) for n in (35, 50, 60)]
            for O in demos:
                model.partial_fit(O)
            for O in demos:
                self.assertLess(aligned_rms(model.generate(len(O)), O), 0.05,
                                label)

    def test_left_to_right(self):
        model = TGARHMM().partial_fit(demonstration("RAR180", 60))
        A = model.transmat_
        earlier = model.phase_[None, :] < model.phase_[:, None] - 0.05
        self.assertTrue(np.all(A[earlier] == 0))
        np.testing.assert_allclose(A.sum(axis=1), 1.0)
        path = model.state_path()
        self.assertTrue(np.all(np.diff(model.phase_[path]) > 0))


class TestMotorClasses(unittest.TestCase):
    def setUp(self):
        self.rng = np.random.default_rng(1)

    def learn(self, repertoire, labels, reps=2):
        for _ in range(reps):
            for label in labels:
                n = int(self.rng.integers(30, 61))
                repertoire.learn_segment(demonstration(label, n, self.rng,
                                                       0.003))

    def test_repetitions_share_a_class_and_primitives_differ(self):
        repertoire = MotorClasses(covariance_floor=1e-3)
        labels = list(LABELS)
        self.learn(repertoire, labels, reps=2)
        classes = repertoire.segment_classes_
        by_label = {}
        for label, c in zip(labels * 2, classes):
            by_label.setdefault(label, set()).add(c)
        # Every primitive in one class, every class one primitive.
        self.assertTrue(all(len(v) == 1 for v in by_label.values()),
                        by_label)
        self.assertEqual(len(repertoire.classes_), len(labels))

    def test_a_raise_is_not_its_lower(self):
        repertoire = MotorClasses(covariance_floor=1e-3)
        self.learn(repertoire, ["RAR180"], reps=1)
        c, score = repertoire.classify(demonstration("RAL180", 45))
        self.assertEqual(c, -1)
        c, score = repertoire.classify(demonstration("RAR180", 45))
        self.assertEqual(c, 0)

    def test_learning_a_new_primitive_forgets_nothing(self):
        repertoire = MotorClasses(covariance_floor=1e-3)
        first = ["RAR180", "RAL180", "RBAF", "LBAF"]
        self.learn(repertoire, first, reps=2)
        probes = [demonstration(label, 45) for label in first]
        before = [repertoire.classify(O)[0] for O in probes]
        generated = [m.generate(50) for m in repertoire.classes_]
        self.learn(repertoire, ["BAR90", "BAL90", "RRAF90"], reps=2)
        self.assertEqual([repertoire.classify(O)[0] for O in probes], before)
        for g, m in zip(generated, repertoire.classes_):
            np.testing.assert_array_equal(m.generate(50), g)

    def test_compression_and_error(self):
        repertoire = MotorClasses(covariance_floor=1e-3)
        self.learn(repertoire, ["RAR180"], reps=3)
        self.assertAlmostEqual(repertoire.compression_ratio(),
                               repertoire.n_samples_seen_
                               / repertoire.n_nodes_)
        self.assertGreater(repertoire.generalization_error(), 0)


class TestFixedHMMAblation(unittest.TestCase):
    def test_fixed_size_classes_separate_repeat_and_regenerate(self):
        rng = np.random.default_rng(2)
        repertoire = MotorClasses(covariance_floor=1e-3, model="fixed_hmm",
                                  n_states=8)
        labels = ["RAR180", "RAL180", "RBAF", "LBAF", "RAR90"]
        demos = []
        for _ in range(2):
            for label in labels:
                O = demonstration(label, int(rng.integers(30, 61)), rng,
                                  0.003)
                demos.append(O)
                repertoire.learn_segment(O)
        classes = repertoire.segment_classes_
        self.assertEqual(classes[:5], classes[5:])
        self.assertEqual(len(set(classes)), 5)
        for model in repertoire.classes_:
            self.assertEqual(model.n_states_, 8)
            np.testing.assert_allclose(model.transmat_.sum(axis=1), 1.0)
            self.assertTrue(np.all(np.tril(model.transmat_, -1) == 0))
        for O, c in zip(demos, classes):
            generated = repertoire.classes_[c].generate(len(O))
            self.assertLess(aligned_rms(generated, O), 0.05)
        with self.assertRaisesRegex(ValueError, "model must be"):
            MotorClasses(model="lstm")

    def test_baum_welch_climbs_and_stops_when_it_converges(self):
        rng = np.random.default_rng(5)
        demos = [demonstration("RAR180", int(rng.integers(30, 61)), rng,
                               0.003) for _ in range(3)]
        models = {}
        for tol in (-np.inf, 1e-2):
            # A floor far below the data's variance: adding it after each
            # M step would otherwise cost likelihood.
            models[tol] = FixedHMM(n_states=6, n_iter=30, tol=tol,
                                   covariance_floor=1e-6)
            for O in demos:
                models[tol].partial_fit(O)
        # EM never lowers the likelihood (up to rounding)...
        path = np.array(models[-np.inf].log_likelihoods_)
        self.assertEqual(len(path), 30)
        self.assertTrue(np.all(np.diff(path) > -1e-6 * np.abs(path[1:])))
        # ... and a tolerance stops it once the gain falls below it.
        converged = models[1e-2]
        self.assertLess(converged.n_iter_, 30)
        np.testing.assert_allclose(converged.log_likelihoods_,
                                   path[:converged.n_iter_])


class TestProperties(unittest.TestCase):
    def assert_valid(self, model, O):
        model.partial_fit(O)
        model.partial_fit(O[::-1])
        for C in model.gaussians.covariances_:
            self.assertTrue(np.all(np.isfinite(C)))
            self.assertGreater(np.linalg.eigvalsh(C).min(), 0)
        self.assertTrue(np.all(np.isfinite(model.transmat_)))
        np.testing.assert_allclose(model.transmat_.sum(axis=1), 1.0,
                                   atol=1e-9)
        np.testing.assert_allclose(model.startprob_.sum(), 1.0, atol=1e-9)
        self.assertTrue(np.all(np.isfinite(model.generate(10))))

    @settings(max_examples=40, deadline=None)
    @given(arrays(np.float64, st.tuples(st.integers(2, 25), st.just(3)),
                  elements=st.floats(-5, 5)),
           st.floats(0.05, 0.99))
    def test_random_finite_input_keeps_the_model_valid(self, O, vigilance):
        self.assert_valid(TGARHMM(vigilance=vigilance), O)

    @settings(max_examples=25, deadline=None)
    @given(arrays(np.float64, st.tuples(st.integers(2, 25), st.just(3)),
                  elements=st.floats(-5, 5)),
           st.integers(2, 6))
    def test_random_finite_input_keeps_a_fixed_hmm_valid(self, O, n_states):
        self.assert_valid(FixedHMM(n_states=n_states, n_iter=5,
                                   covariance_floor=1e-3), O)


if __name__ == "__main__":
    unittest.main()
