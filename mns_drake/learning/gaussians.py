"""Gaussian states: the emissions of F5's HMMs and the nodes of a TGARM.

``GaussianNodes`` holds n Gaussians (means, covariances and their Cholesky
factors) and evaluates Eq 14 (log-likelihoods) and Eq 15 (the match
function) for all of them at once, in log space through each Cholesky
factor: the densities over- and underflow in more than a few dimensions.
A TGARM (``tgarm.py``) grows its nodes by adaptive resonance; FixedHMM
(``fixed_hmm.py``) sets its states by Baum-Welch.
"""

from __future__ import annotations

import numpy as np


def gaussian_log_likelihoods(O, means, cholesky_inv, half_logdet):
    """log N(o_t; mu_j, Gamma_j) of Eq 14 for every row o_t of O and node j
    (T x n), from the nodes' means, inverse Cholesky factors L_j^-1 and
    1/2 log |Gamma_j|. Through the inverse factors (covariances are
    floored, so they are well conditioned): 6x faster than a solve per
    frame, equal to 1e-13."""
    diff = O[:, None, :] - means[None]
    y = np.matmul(cholesky_inv[None], diff[..., None])[..., 0]
    return (-0.5 * np.sum(y * y, axis=2) - half_logdet
            - 0.5 * means.shape[1] * np.log(2 * np.pi))


def covariance_matrix(Y, dim: int) -> np.ndarray:
    """``Y`` as a dim x dim covariance: a scalar (times the identity), a
    vector (the diagonal) or a matrix."""
    Y = np.asarray(Y, float)
    if Y.ndim == 0:
        Y = Y * np.eye(dim)
    elif Y.ndim == 1:
        Y = np.diag(Y)
    if Y.shape != (dim, dim):
        raise ValueError(f"initial_covariance must be a scalar, a {dim}"
                         f"-vector or {dim}x{dim}, not {Y.shape}")
    return Y


class GaussianNodes:
    """n Gaussian nodes in ``dim`` dimensions.

    Attributes
    ----------
    means_ (n x dim), covariances_ (n x dim x dim), cholesky_ (their lower
    Cholesky factors), Y_ (dim x dim): the covariance a new node starts
    with, under which the ends of a sequence are tested (Eq 15).
    """

    def __init__(self, dim: int, Y):
        self.Y_ = covariance_matrix(Y, dim)
        self.means_ = np.zeros((0, dim))
        self.covariances_ = np.zeros((0, dim, dim))
        self.cholesky_ = np.zeros((0, dim, dim))

    @property
    def n_nodes_(self) -> int:
        return len(self.means_)

    def set(self, means, covariances) -> None:
        """Replaces every node."""
        self.means_ = np.asarray(means, float)
        self.covariances_ = np.asarray(covariances, float)
        self.cholesky_ = np.linalg.cholesky(self.covariances_)

    def mahalanobis2(self, o) -> np.ndarray:
        """Squared Mahalanobis distance of o to every node."""
        diff = o[None] - self.means_
        # Solve L y = diff for every node at once.
        y = np.linalg.solve(self.cholesky_, diff[..., None])[..., 0]
        return np.sum(y * y, axis=1)

    def half_logdet(self) -> np.ndarray:
        """1/2 log |Gamma_j| of every node, from its Cholesky factor."""
        return np.sum(np.log(np.diagonal(self.cholesky_, axis1=1, axis2=2)),
                      axis=1)

    def cholesky_inv(self) -> np.ndarray:
        """L_j^-1 of every node's Cholesky factor (Eq 14 through products,
        see ``gaussian_log_likelihoods``)."""
        return np.linalg.inv(self.cholesky_)

    def log_likelihood(self, o) -> np.ndarray:
        """log p(o | j) of Eq 14 for every node."""
        return self.log_likelihoods(np.asarray(o, float)[None])[0]

    def log_likelihoods(self, O) -> np.ndarray:
        """log p(o_t | j) of Eq 14 for every frame (rows of O) and node
        (T x n) at once: F5 classifies each segment against every node of
        every class."""
        return gaussian_log_likelihoods(
            np.asarray(O, float), self.means_, self.cholesky_inv(),
            self.half_logdet())

    def match(self, o) -> np.ndarray:
        """The match function of Eq 15 for every node."""
        return np.exp(-0.5 * self.mahalanobis2(o))
