"""TGARM: the Topological Gaussian Adaptive Resonance Map (Eqs 14-18).

Each node is a Gaussian (mean xi, covariance Gamma, count n). An
observation's candidates are the nodes in order of likelihood (Eq 14,
compared in log space through each node's Cholesky factor, since the
densities over- and underflow in more than a few dimensions). The first
candidate whose match function passes the vigilance test (Eq 15)
resonates and learns the observation (Eqs 16-18); if none passes, a new
node is added. An edge links the previous winner to the current one.

Algorithm 1 as printed is inconsistent: step 10 updates the winner after a
new node was added, and steps 13-15 reset a node that passed. This
implements the evident intent described above (paper_notes.md).

Also as printed, a new node starts with n = 0 and is then updated by
Eqs 16-18, which gives Gamma = 0 (singular). Here a new node starts with
xi = O, Gamma = Y, n = 1. Eq 18 uses the updated mean (Williamson's
Gaussian ART), and every covariance keeps its eigenvalues >= a floor so a
held pose cannot collapse a node.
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


class TGARM:
    """A topological map of Gaussian nodes grown by adaptive resonance.

    Parameters
    ----------
    vigilance : rho of Eq 15, in (0, 1); higher gives more, tighter nodes.
    initial_covariance : Y, a new node's covariance: a scalar (times the
        identity), a vector (diagonal) or a matrix. The paper: diag(0.3).
    covariance_floor : the smallest eigenvalue a covariance may have.

    Attributes
    ----------
    means_ (n_nodes x dim), covariances_ (n_nodes x dim x dim), counts_,
    edges_ : adjacency counts (n_nodes x n_nodes), edges_[i, j] = how often
    node j won right after node i. n_samples_seen_.
    """

    def __init__(self, *, vigilance=0.85, initial_covariance=0.3,
                 covariance_floor=1e-4):
        if not 0 < vigilance < 1:
            raise ValueError(f"vigilance must be in (0, 1), not {vigilance}")
        self.vigilance = vigilance
        self.initial_covariance = initial_covariance
        self.covariance_floor = covariance_floor

    def get_params(self):
        return {k: v for k, v in vars(self).items() if not k.endswith("_")}

    # -- state ---------------------------------------------------------------

    @property
    def n_nodes_(self) -> int:
        return len(self.counts_) if hasattr(self, "counts_") else 0

    def _init(self, dim):
        self.dim_ = dim
        Y = np.asarray(self.initial_covariance, float)
        if Y.ndim == 0:
            Y = Y * np.eye(dim)
        elif Y.ndim == 1:
            Y = np.diag(Y)
        if Y.shape != (dim, dim):
            raise ValueError(f"initial_covariance must be a scalar, a {dim}"
                             f"-vector or {dim}x{dim}, not {Y.shape}")
        self.Y_ = Y
        self.means_ = np.zeros((0, dim))
        self.covariances_ = np.zeros((0, dim, dim))
        self.cholesky_ = np.zeros((0, dim, dim))
        self.counts_ = np.zeros(0, int)
        self.edges_ = np.zeros((0, 0), int)
        self.n_samples_seen_ = 0
        self.previous_winner_ = -1

    def _add_node(self, o) -> int:
        self.means_ = np.vstack([self.means_, o])
        self.covariances_ = np.concatenate([self.covariances_, self.Y_[None]])
        self.cholesky_ = np.concatenate(
            [self.cholesky_, np.linalg.cholesky(self.Y_)[None]])
        self.counts_ = np.r_[self.counts_, 1]
        self.edges_ = np.pad(self.edges_, ((0, 1), (0, 1)))
        return self.n_nodes_ - 1

    def _learn(self, j, o):
        """Eqs 16-18 for node j, then the covariance floor."""
        self.counts_[j] += 1
        n = self.counts_[j]
        self.means_[j] += (o - self.means_[j]) / n
        d = o - self.means_[j]
        G = (1 - 1 / n) * self.covariances_[j] + np.outer(d, d) / n
        w, V = np.linalg.eigh(0.5 * (G + G.T))
        G = (V * np.maximum(w, self.covariance_floor)) @ V.T
        self.covariances_[j] = G
        self.cholesky_[j] = np.linalg.cholesky(G)

    # -- Eqs 14-15 -----------------------------------------------------------

    def mahalanobis2(self, o) -> np.ndarray:
        """Squared Mahalanobis distance of o to every node."""
        diff = o[None] - self.means_
        # Solve L y = diff for every node at once.
        y = np.linalg.solve(self.cholesky_, diff[..., None])[..., 0]
        return np.sum(y * y, axis=1)

    def _half_logdet(self) -> np.ndarray:
        """1/2 log |Gamma_j| of every node, from its Cholesky factor."""
        return np.sum(np.log(np.diagonal(self.cholesky_, axis1=1, axis2=2)),
                      axis=1)

    def _cholesky_inv(self) -> np.ndarray:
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
            np.asarray(O, float), self.means_, self._cholesky_inv(),
            self._half_logdet())

    def match(self, o) -> np.ndarray:
        """The match function of Eq 15 for every node."""
        return np.exp(-0.5 * self.mahalanobis2(o))

    # -- learning ------------------------------------------------------------

    def learn_one(self, o) -> int:
        """Learns one observation (Algorithm 1); returns the winner."""
        o = np.asarray(o, float)
        if not hasattr(self, "counts_"):
            self._init(o.shape[0])
        if o.shape != (self.dim_,) or not np.all(np.isfinite(o)):
            raise ValueError(f"observation must be {self.dim_} finite "
                             f"values, not {o}")
        winner = -1
        if self.n_nodes_:
            d2 = self.mahalanobis2(o)
            ll = -0.5 * d2 - self._half_logdet()
            # Candidates by likelihood; the first that passes resonates.
            passes = np.exp(-0.5 * d2) >= self.vigilance
            for j in np.argsort(-ll):
                if passes[j]:
                    winner = int(j)
                    break
        if winner < 0:
            winner = self._add_node(o)
        else:
            self._learn(winner, o)
        if self.previous_winner_ >= 0 and self.previous_winner_ != winner:
            self.edges_[self.previous_winner_, winner] += 1
        self.previous_winner_ = winner
        self.n_samples_seen_ += 1
        return winner

    def partial_fit(self, O):
        """Learns one sequence of observations; returns self."""
        self.learn_sequence(O)
        return self

    def learn_sequence(self, O) -> np.ndarray:
        """Learns one sequence of observations (rows, in time order; the
        first is not linked to the previous sequence's last); returns the
        winner of each."""
        O = np.atleast_2d(np.asarray(O, float))
        if not np.all(np.isfinite(O)):
            raise ValueError("partial_fit: the sequence holds NaN or "
                             "infinite values")
        self.previous_winner_ = -1
        winners = np.array([self.learn_one(o) for o in O], int)
        self.previous_winner_ = -1
        return winners

    def predict(self, O) -> np.ndarray:
        """The most likely node of each observation (no learning)."""
        O = np.atleast_2d(np.asarray(O, float))
        return np.argmax(self.log_likelihoods(O), axis=1)
