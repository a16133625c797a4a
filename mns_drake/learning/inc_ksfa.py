"""Incremental (kernel) slow feature analysis: the paper's Eqs 1-11.

Three estimators with one interface, for STSp and its ablations:

- ``IncrementalKernelSFA``: the paper's Inc-KSFA. Frames are expanded by an
  RBF kernel against a bounded dictionary (the reduced set), whitened
  incrementally by the partitioned SVD update of Eq 10, and the slow
  features come from the derivative covariance of Eq 11 (Eqs 7-8).
- ``IncrementalLinearSFA``: the same on the raw inputs (Eqs 5-7).
- ``IncrementalPCA``: the whitened principal components, no slowness.

All follow scikit-learn's conventions: hyper-parameters in the
constructor, ``partial_fit(X)`` on consecutive frames (rows of X, in time
order, continuing the stream), learned attributes ending in ``_``.

References
----------
Dawood & Loo, PLOS ONE 2016, Eqs 1-13. Ross, Lim, Lin & Yang (2008),
"Incremental learning for robust visual tracking" (the SVD update with the
mean correction). Chan, Golub & LeVeque (1979) (pairwise scatter update).
"""

from __future__ import annotations

import copy

import numpy as np
import scipy.linalg

from mns_drake.learning.base import Estimator

# Squared singular values (eigenvalues of the Gram matrix of Eq 10's Psi)
# below this (relative) are numerically zero and dropped: the square of
# about 1e-7, the precision on s of an eigen-decomposition of s^2.
_GRAM_EPS = 1e-14
# A direction whose standard deviation is below this is constant: it is
# never whitened (a still image must not have its rounding noise blown up).
_STD_FLOOR = 1e-6


def update_centered_svd(U, s, mean, n, Z, *, max_rank=None):
    """One partitioned SVD update of centred data (Eqs 9-10).

    ``U`` (m x k), ``s`` (k) are the left singular vectors and values of the
    centred data seen so far (``n`` samples of mean ``mean``); ``Z`` holds
    new samples as rows. Returns the updated (U, s, mean, n).

    Eq 10 as printed misses the mean correction: with a moving mean the
    centred old data is no longer centred on the new mean. Following Ross
    et al. (2008), the new block gets one extra column,
    sqrt(nA nB / (nA + nB)) (mu_B - mu_A), before the QR step; then the
    update is exact (no forgetting). Gram-Schmidt is done twice so that
    [U Q] stays orthonormal over long streams.

    The left singular vectors and values of Psi are taken from the
    eigen-decomposition of Psi Psi^T (its eigenvalues are s^2): half the
    cost of Psi's SVD at the dictionary's 500 atoms, and exact
    but for directions below sqrt(1e-14) of the largest, which whitening
    never uses (``whiten_tol``). Once U spans the whole space (k = m: a
    full kernel dictionary's expansion is full rank) the new block has no
    residual and there is no QR step: Psi = [D, U^T B].
    """
    nB = Z.shape[0]
    mu_B = Z.mean(axis=0)
    B = (Z - mu_B).T
    if n > 0:
        B = np.column_stack([B, np.sqrt(n * nB / (n + nB)) * (mu_B - mean)])
    mean_new = (n * mean + nB * mu_B) / (n + nB) if n > 0 else mu_B
    proj = U.T @ B
    if U.shape[1] == U.shape[0] > 0:
        basis, R = U, None
    else:
        resid = B - U @ proj
        again = U.T @ resid
        resid -= U @ again
        proj += again
        Q, R = np.linalg.qr(resid)
        basis = np.hstack([U, Q])
    # Psi Psi^T by blocks, Psi = [[D, U^T B], [0, R]]: D's block is diagonal.
    gram = proj @ proj.T
    gram[np.diag_indices_from(gram)] += s * s
    if R is not None:
        RP = R @ proj.T
        gram = np.block([[gram, RP.T], [RP, R @ R.T]])
    w, V = np.linalg.eigh(gram)
    w, V = w[::-1], V[:, ::-1]
    keep = w > _GRAM_EPS * max(w[0], 1e-300)
    if max_rank is not None:
        keep[max_rank:] = False
    return basis @ V[:, keep], np.sqrt(w[keep]), mean_new, n + nB


def merge_scatter(mean_A, scatter_A, n_A, Z):
    """Chan's pairwise update of a mean and scatter matrix by rows Z
    (Eq 11)."""
    n_B = Z.shape[0]
    mean_B = Z.mean(axis=0)
    D = Z - mean_B
    scatter_B = D.T @ D
    if n_A == 0:
        return mean_B, scatter_B, n_B
    d = mean_A - mean_B
    scatter = scatter_A + scatter_B + (n_A * n_B / (n_A + n_B)) * np.outer(d,
                                                                           d)
    return (n_A * mean_A + n_B * mean_B) / (n_A + n_B), scatter, n_A + n_B


class _IncrementalWhitening(Estimator):
    """The shared machinery: expansion, incremental whitening, derivatives.

    Subclasses define ``_expand`` (frames -> expanded vectors z, Eq 7's
    z = h(x)) and may grow the expansion as they learn. Learning rebinds
    the learned attributes and never writes into their arrays, so a
    shallow copy is a snapshot that later learning leaves alone (STSp's
    copy on write relies on it).
    """

    def __init__(self, *, n_components=8, whiten_tol=1e-3, max_rank=None):
        self.n_components = n_components
        self.whiten_tol = whiten_tol
        self.max_rank = max_rank

    # -- learning ----------------------------------------------------------

    def _init_stats(self, m):
        self.n_samples_seen_ = 0
        self.mean_ = np.zeros(m)
        self.components_ = np.zeros((m, 0))     # U of Eq 10
        self.singular_values_ = np.zeros(0)     # D of Eq 10
        self.n_derivatives_ = 0
        self.derivative_mean_ = np.zeros(m)
        self.derivative_scatter_ = np.zeros((m, m))
        self.last_frame_ = None
        self.W_ = np.zeros((m, 0))
        self.slowness_ = np.zeros(0)

    def _pad_stats(self, m):
        """Extends the statistics to an expansion of size m; earlier samples
        count as zero along the new coordinates."""
        grow = m - len(self.mean_)
        if grow <= 0:
            return
        self.mean_ = np.r_[self.mean_, np.zeros(grow)]
        self.components_ = np.vstack([self.components_,
                                      np.zeros((grow,
                                                self.components_.shape[1]))])
        self.derivative_mean_ = np.r_[self.derivative_mean_, np.zeros(grow)]
        self.derivative_scatter_ = np.pad(self.derivative_scatter_,
                                          ((0, grow), (0, grow)))

    def partial_fit(self, X):
        """Learns from consecutive frames X (n_frames x n_inputs)."""
        X = np.atleast_2d(np.asarray(X, dtype=float))
        if not np.all(np.isfinite(X)):
            raise ValueError("partial_fit: X holds NaN or infinite values")
        if not hasattr(self, "n_samples_seen_"):
            self._init_stats(0)
        self._grow(X)
        Z = self._expand(X)
        self._pad_stats(Z.shape[1])
        (self.components_, self.singular_values_, self.mean_,
         self.n_samples_seen_) = update_centered_svd(
            self.components_, self.singular_values_, self.mean_,
            self.n_samples_seen_, Z, max_rank=self.max_rank)
        if self.last_frame_ is not None:
            Z = np.vstack([self._expand(self.last_frame_[None]), Z])
        if Z.shape[0] > 1:
            (self.derivative_mean_, self.derivative_scatter_,
             self.n_derivatives_) = merge_scatter(
                self.derivative_mean_, self.derivative_scatter_,
                self.n_derivatives_, np.diff(Z, axis=0))
        self.last_frame_ = X[-1].copy()
        self._solve()
        return self

    def fit(self, X):
        for attr in [a for a in vars(self) if a.endswith("_")
                     or a in getattr(self, "_transient", ())]:
            delattr(self, attr)
        return self.partial_fit(X)

    def _grow(self, X):
        """Grows the expansion (the kernel dictionary); none by default."""

    def is_novel(self, x) -> bool:
        """Whether frame x would grow the expansion (never, by default)."""
        return False

    def _whitening(self):
        """S with S^T C S = I on the data seen (unit variance, Eqs 3-4):
        U D^-1 scaled by sqrt(n), over singular values above whiten_tol
        times the largest and above a standard deviation of 1e-6 (the
        floors that keep W = U D^-1 finite)."""
        s = self.singular_values_
        floor = _STD_FLOOR * np.sqrt(max(self.n_samples_seen_, 1))
        if len(s) == 0 or s[0] <= floor:
            return np.zeros((len(self.mean_), 0))
        keep = s > max(self.whiten_tol * s[0], floor)
        return self.components_[:, keep] * (np.sqrt(self.n_samples_seen_)
                                            / s[keep])

    def _solve(self):
        """Slow features: the eigenvectors of S^T Cdot S with the smallest
        eigenvalues (Eqs 6-8)."""
        S = self._whitening()
        if S.shape[1] == 0 or self.n_derivatives_ == 0:
            self.W_, self.slowness_ = S[:, :0], np.zeros(0)
            return
        Cdot = self.derivative_scatter_ / self.n_derivatives_
        # Only the J slowest of up to max_dictionary directions are used:
        # LAPACK's MRRR solver computes just those (3x faster at 500).
        J = min(self.n_components, S.shape[1])
        H, R = scipy.linalg.eigh(S.T @ Cdot @ S, subset_by_index=[0, J - 1],
                                 driver="evr", check_finite=False)
        self.W_, self.slowness_ = S @ R, H

    # -- using -------------------------------------------------------------

    def expand(self, X):
        """The expanded vectors z = h(x) of frames X (rows)."""
        return self._expand(np.atleast_2d(np.asarray(X, dtype=float)))

    def transform(self, X):
        """The output signals y = W^T (z - mu_z) of frames X (Eq 7)."""
        return (self.expand(X) - self.mean_) @ self.W_

    def change(self, x_prev, x):
        """delta of Eq 12: the squared change between two consecutive frames
        in the space of the learned output signals."""
        dz = self.expand(np.vstack([x, x_prev]))
        dy = (dz[0] - dz[1]) @ self.W_
        return float(dy @ dy)

    def state_nbytes(self) -> int:
        """Bytes held by the learned state (bounded: see the class)."""
        return sum(v.nbytes for k, v in vars(self).items()
                   if k.endswith("_") and isinstance(v, np.ndarray))


class IncrementalLinearSFA(_IncrementalWhitening):
    """Incremental linear SFA (Eqs 1-7, 9-11 with h(x) = x).

    Parameters
    ----------
    n_components : number of slow features kept (the slowest first).
    whiten_tol : principal directions whose singular value is below this
        times the largest are not whitened (regularises rank deficiency).
    max_rank : at most this many principal directions are tracked (bounds
        the per-frame cost for high-dimensional inputs; ``None`` = exact).
    """

    def _expand(self, X):
        return X


class IncrementalPCA(_IncrementalWhitening):
    """The ablation of slowness: whitened principal components.

    The same interface and incremental whitening (Eqs 9-10) as the SFA
    estimators, but the outputs are the ``n_components`` leading whitened
    principal components of the raw inputs instead of the slowest ones.
    """

    def _expand(self, X):
        return X

    def _solve(self):
        S = self._whitening()
        J = min(self.n_components, S.shape[1])
        self.W_ = S[:, :J]
        self.slowness_ = np.zeros(J)


class IncrementalKernelSFA(_IncrementalWhitening):
    """Inc-KSFA (Eqs 7-11) with a bounded kernel dictionary.

    The feature space F of the RBF kernel kappa(a, b) = exp(-gamma |a-b|^2)
    is represented on the span of a dictionary D of at most
    ``max_dictionary`` frames: a frame x maps to its coordinates in an
    orthonormal basis of span phi(D), z(x) = L^-1 k_D(x) with K_DD = L L^T
    (the Nystrom map, docs/paper_readings.md; with D = all frames this is batch
    kernel SFA). Incremental whitening (Eq 10) and the derivative
    covariance (Eq 11) run on z.

    Dictionary rule (approximate linear dependence): a frame whose residual
    distance to span phi(D), kappa(x, x) - |z(x)|^2, exceeds
    ``ald_threshold`` joins D while D has fewer than ``max_dictionary``
    atoms. Samples seen before an atom joined count as zero along its new
    coordinate (they were within ``ald_threshold`` of the old span, so the
    error is bounded by it). Bound: the state is O(m^2 + m d) for m =
    ``max_dictionary`` atoms of d inputs, and a block update costs
    O(m (k + b)^2 + b m d) for k <= m whitened directions and b frames,
    however long the stream runs.

    Parameters
    ----------
    n_components, whiten_tol : as for ``IncrementalLinearSFA``.
    gamma : RBF width (1 / squared input distance).
    max_dictionary : the dictionary budget m.
    ald_threshold : residual a frame needs to join the dictionary.
    dictionary : optional fixed dictionary (rows); then none is learned.
    """

    def __init__(self, *, n_components=8, gamma=1.0, max_dictionary=150,
                 ald_threshold=0.05, whiten_tol=1e-3, dictionary=None):
        super().__init__(n_components=n_components, whiten_tol=whiten_tol)
        self.gamma = gamma
        self.max_dictionary = max_dictionary
        self.ald_threshold = ald_threshold
        self.dictionary = dictionary

    # Not learned state (never saved, shared by copies): kernel rows of
    # recent frames, and the dictionary's squared norms.
    _transient = ("_row_cache", "_dictionary_sq")
    _ROW_CACHE_SIZE = 64

    def __copy__(self):
        other = self.__class__.__new__(self.__class__)
        for key, value in vars(self).items():
            setattr(other, key, dict(value) if key in self._transient
                    and isinstance(value, dict) else value)
        return other

    def __deepcopy__(self, memo):
        other = copy.copy(self)
        for key, value in vars(self).items():
            if key not in self._transient:
                setattr(other, key, copy.deepcopy(value, memo))
        return other

    def _rbf(self, d2):
        return np.exp(-self.gamma * np.maximum(d2, 0.0))

    def _kernel(self, A, B):
        return self._rbf(np.sum(A * A, axis=1)[:, None]
                         + np.sum(B * B, axis=1)[None] - 2 * A @ B.T)

    def _kernel_rows(self, X):
        """kappa(x, D) for the frames X (rows). A frame is tested for
        novelty, learned and expanded, each against the same dictionary:
        its row is computed once and kept for a few frames (a pure memo:
        a row is always that of the current dictionary, so results do not
        depend on what was cached)."""
        cache = self.__dict__.setdefault("_row_cache", {})
        D = self.dictionary_
        sq = self.__dict__.get("_dictionary_sq")
        if sq is None or len(sq) != len(D):
            sq = self._dictionary_sq = np.sum(D * D, axis=1)
        rows = np.empty((len(X), len(D)))
        for i, x in enumerate(X):
            key = x.tobytes()
            k = cache.pop(key, None)
            if k is None or len(k) != len(D):
                k = self._rbf(x @ x + sq - 2 * (D @ x))
            cache[key] = rows[i] = k
        while len(cache) > self._ROW_CACHE_SIZE:
            cache.pop(next(iter(cache)))
        return rows

    def _grow(self, X):
        if not hasattr(self, "dictionary_"):
            D = (np.asarray(self.dictionary, float) if self.dictionary
                 is not None else X[:1])
            self.dictionary_ = D.copy()
            # The jitter keeps L finite for (near-)duplicate atoms.
            K = self._kernel(D, D) + 1e-10 * np.eye(len(D))
            self.chol_ = np.linalg.cholesky(K)
            # L^-1 is kept too: a product is much cheaper than a solve.
            self.chol_inv_ = scipy.linalg.solve_triangular(
                self.chol_, np.eye(len(D)), lower=True)
        if self.dictionary is not None:
            return
        for x in X:
            if len(self.dictionary_) >= self.max_dictionary:
                return
            residual, z = self._residual(x)
            if residual > self.ald_threshold:
                m = len(self.dictionary_)
                L = np.zeros((m + 1, m + 1))
                L[:m, :m] = self.chol_
                L[m, :m] = z
                L[m, m] = np.sqrt(residual)
                L_inv = np.zeros((m + 1, m + 1))
                L_inv[:m, :m] = self.chol_inv_
                L_inv[m, :m] = -(z @ self.chol_inv_) / L[m, m]
                L_inv[m, m] = 1.0 / L[m, m]
                self.chol_, self.chol_inv_ = L, L_inv
                self.dictionary_ = np.vstack([self.dictionary_, x])

    def _residual(self, x):
        """The ALD residual of frame x and its coordinates z(x)."""
        z = self.chol_inv_ @ self._kernel_rows(x[None])[0]
        return 1.0 - z @ z, z

    def is_novel(self, x) -> bool:
        if not hasattr(self, "dictionary_"):
            return True
        return (self.dictionary is None
                and len(self.dictionary_) < self.max_dictionary
                and self._residual(np.asarray(x, float))[0]
                > self.ald_threshold)

    def _expand(self, X):
        return self._kernel_rows(X) @ self.chol_inv_.T
