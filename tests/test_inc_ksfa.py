"""Inc-KSFA, linear SFA and PCA against batch references (scipy eigh).

Tolerance: outputs agree with the batch solution to 1e-6 (absolute, on
unit-variance signals) up to the sign of each feature, for features whose
slowness is well separated from the next.
"""

import copy
import unittest

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from mns_drake.learning.batch_sfa import batch_kernel_sfa, batch_linear_sfa
from mns_drake.learning.inc_ksfa import (
    IncrementalKernelSFA,
    IncrementalLinearSFA,
    IncrementalPCA,
    update_centered_svd,
)


def wiskott_signal(n=240):
    """Wiskott & Sejnowski's example: the slow source sin(t) is hidden
    nonlinearly in two fast-varying inputs."""
    t = np.linspace(0, 2 * np.pi, n)
    x1 = np.sin(t) + np.cos(11 * t) ** 2
    x2 = np.cos(11 * t)
    return np.column_stack([x1, x2]), np.sin(t)


def assert_same_up_to_sign(test, A, B, atol):
    for j in range(A.shape[1]):
        sign = np.sign(A[:, j] @ B[:, j])
        np.testing.assert_allclose(A[:, j], sign * B[:, j], atol=atol,
                                   err_msg=f"feature {j}")


class TestCopies(unittest.TestCase):
    def test_a_shallow_copy_is_a_snapshot(self):
        # STSp copies a model shallowly before it learns (copy on write):
        # learning must rebind the learned arrays, never write into them.
        X, _ = wiskott_signal()
        for model in (IncrementalKernelSFA(n_components=2, gamma=0.5),
                      IncrementalLinearSFA(n_components=2),
                      IncrementalPCA(n_components=2)):
            model.partial_fit(X[:60])
            snapshot = copy.copy(model)
            saved = {k: np.array(v) for k, v in vars(model).items()
                     if isinstance(v, np.ndarray)}
            model.partial_fit(X[60:200])
            for key, value in saved.items():
                np.testing.assert_array_equal(getattr(snapshot, key), value,
                                              err_msg=key)
            self.assertNotEqual(snapshot.n_samples_seen_,
                                model.n_samples_seen_)


class TestSvdUpdate(unittest.TestCase):
    def check(self, m, blocks):
        """Block updates from nothing against one SVD of all the data."""
        X = np.random.default_rng(m).normal(size=(sum(blocks), m)) @ \
            np.diag(np.linspace(1.0, 0.05, m))
        U, s, mean, n = np.zeros((m, 0)), np.zeros(0), np.zeros(m), 0
        start = 0
        for b in blocks:
            U, s, mean, n = update_centered_svd(U, s, mean, n,
                                                X[start:start + b])
            start += b
        U_ref, s_ref, _ = np.linalg.svd((X - X.mean(axis=0)).T,
                                        full_matrices=False)
        k = min(m, len(X) - 1)
        np.testing.assert_allclose(mean, X.mean(axis=0), atol=1e-12)
        np.testing.assert_allclose(s, s_ref[:k], rtol=1e-9)
        assert_same_up_to_sign(self, U, U_ref[:, :k], atol=1e-8)
        return U

    def test_updates_before_full_rank_are_exact(self):
        # 30 samples in 40 dimensions: the QR step of Eq 10 every block.
        self.check(40, [1, 9, 20])

    def test_updates_at_full_rank_are_exact(self):
        # Full rank after the first block: the later ones take the k x k
        # core's eigenvectors instead of Psi's SVD.
        U = self.check(8, [20, 5, 1, 30])
        np.testing.assert_allclose(U.T @ U, np.eye(8), atol=1e-12)


class TestKernelSFA(unittest.TestCase):
    def test_matches_batch_kernel_sfa_with_the_full_dictionary(self):
        X, _ = wiskott_signal()
        model = IncrementalKernelSFA(n_components=3, gamma=0.5,
                                     dictionary=X, whiten_tol=1e-3)
        for block in np.array_split(X, 17):       # uneven blocks
            model.partial_fit(block)
        Y = model.transform(X)
        Y_batch = batch_kernel_sfa(X, 0.5, 3, 1e-3)
        assert_same_up_to_sign(self, Y, Y_batch, atol=1e-6)

    def test_finds_the_hidden_slow_source(self):
        X, source = wiskott_signal(600)
        model = IncrementalKernelSFA(n_components=2, gamma=0.5,
                                     max_dictionary=80, ald_threshold=0.01)
        for block in np.array_split(X, 60):
            model.partial_fit(block)
        y = model.transform(X)[:, 0]
        self.assertGreater(abs(np.corrcoef(y, source)[0, 1]), 0.98)
        self.assertLessEqual(len(model.dictionary_), 80)

    def test_outputs_are_zero_mean_unit_variance_decorrelated(self):
        X, _ = wiskott_signal()
        model = IncrementalKernelSFA(n_components=4, gamma=0.5,
                                     dictionary=X)
        for block in np.array_split(X, 10):
            model.partial_fit(block)
        Y = model.transform(X)
        np.testing.assert_allclose(Y.mean(0), 0, atol=1e-8)      # Eq 2
        np.testing.assert_allclose(np.cov(Y.T, bias=True), np.eye(4),
                                   atol=1e-6)                     # Eqs 3-4

    def test_state_is_bounded(self):
        rng = np.random.default_rng(0)
        model = IncrementalKernelSFA(n_components=4, gamma=0.1,
                                     max_dictionary=30, ald_threshold=0.01)
        sizes = []
        for _i in range(40):
            model.partial_fit(rng.normal(size=(50, 20)))
            sizes.append(model.state_nbytes())
        self.assertEqual(len(model.dictionary_), 30)
        self.assertEqual(sizes[10], sizes[-1])
        m, d = 30, 20
        self.assertLessEqual(sizes[-1], 8 * (4 * m * m + 2 * m * d + 10 * m))

    def test_rank_deficient_data_gives_no_nan(self):
        model = IncrementalKernelSFA(n_components=4, gamma=1.0)
        model.partial_fit(np.ones((20, 5)))           # a still image
        self.assertTrue(np.all(np.isfinite(model.transform(np.ones((3, 5))))))
        X = np.repeat(np.arange(10.0)[:, None], 5, axis=1)  # rank one
        model.partial_fit(X)
        Y = model.transform(X)
        self.assertTrue(np.all(np.isfinite(Y)))
        self.assertGreaterEqual(Y.shape[1], 1)

    def test_rejects_non_finite_input_and_keeps_its_state(self):
        X, _ = wiskott_signal()
        model = IncrementalKernelSFA(n_components=2, gamma=0.5)
        model.partial_fit(X[:100])
        before = model.transform(X)
        bad = X[100:110].copy()
        bad[3, 1] = np.nan
        with self.assertRaises(ValueError):
            model.partial_fit(bad)
        np.testing.assert_array_equal(model.transform(X), before)


class TestLinearSFAAndPCA(unittest.TestCase):
    def setUp(self):
        rng = np.random.default_rng(1)
        t = np.linspace(0, 20, 1000)
        sources = np.column_stack([np.sin(0.5 * t), np.sin(2.1 * t),
                                   rng.normal(size=(1000, 3))])
        self.X = sources @ rng.normal(size=(5, 5))
        self.slow = sources[:, 0]

    def test_linear_sfa_matches_batch_linear_sfa(self):
        model = IncrementalLinearSFA(n_components=2, whiten_tol=1e-8)
        for block in np.array_split(self.X, 23):
            model.partial_fit(block)
        assert_same_up_to_sign(self, model.transform(self.X),
                               batch_linear_sfa(self.X, 2), atol=1e-6)
        self.assertGreater(abs(np.corrcoef(model.transform(self.X)[:, 0],
                                           self.slow)[0, 1]), 0.999)

    def test_pca_gives_whitened_principal_components(self):
        model = IncrementalPCA(n_components=3)
        for block in np.array_split(self.X, 9):
            model.partial_fit(block)
        Y = model.transform(self.X)
        np.testing.assert_allclose(np.cov(Y.T, bias=True), np.eye(3),
                                   atol=1e-8)
        # The leading direction is the batch PCA's.
        _, V = np.linalg.eigh(np.cov(self.X.T, bias=True))
        y_batch = (self.X - self.X.mean(0)) @ V[:, -1]
        self.assertGreater(abs(np.corrcoef(Y[:, 0], y_batch)[0, 1]),
                           1 - 1e-9)


class TestProperties(unittest.TestCase):
    @settings(max_examples=30, deadline=None)
    @given(arrays(np.float64, st.tuples(st.integers(2, 30),
                                        st.integers(1, 6)),
                  elements=st.floats(-1e3, 1e3)),
           st.sampled_from(["kernel", "linear", "pca"]))
    def test_random_finite_input_never_gives_nan(self, X, kind):
        model = {"kernel": IncrementalKernelSFA(gamma=0.01, n_components=3),
                 "linear": IncrementalLinearSFA(n_components=3),
                 "pca": IncrementalPCA(n_components=3)}[kind]
        for block in np.array_split(X, 3):
            if len(block):
                model.partial_fit(block)
        Y = model.transform(X)
        self.assertTrue(np.all(np.isfinite(Y)))
        self.assertTrue(np.all(model.singular_values_ >= 0))
        self.assertTrue(np.all(np.isfinite(model.W_)))


if __name__ == "__main__":
    unittest.main()
