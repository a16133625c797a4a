"""TGARM: the Topological Gaussian Adaptive Resonance Map (Eqs 14-18).

Each node is a Gaussian (mean xi, covariance Gamma, count n;
``gaussians.GaussianNodes`` evaluates Eqs 14-15). An observation's
candidates are the nodes in order of likelihood (Eq 14). The first
candidate whose match function passes the vigilance test (Eq 15)
resonates and learns the observation (Eqs 16-18); if none passes, a new
node is added. An edge links the previous winner to the current one.

Algorithm 1 as printed is inconsistent: step 10 updates the winner after a
new node was added, and steps 13-15 reset a node that passed. This
implements the evident intent described above (docs/paper_readings.md).

Also as printed, a new node starts with n = 0 and is then updated by
Eqs 16-18, which gives Gamma = 0 (singular). Here a new node starts with
xi = O, Gamma = Y, n = 1. Eq 18 uses the updated mean (Williamson's
Gaussian ART), and every covariance keeps its eigenvalues >= a floor so a
held pose cannot collapse a node.
"""

from __future__ import annotations

import numpy as np

from mns_drake.learning.base import Estimator
from mns_drake.learning.gaussians import GaussianNodes


class TGARM(Estimator, GaussianNodes):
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

    # -- state ---------------------------------------------------------------

    @property
    def n_nodes_(self) -> int:
        return len(self.counts_) if hasattr(self, "counts_") else 0

    def _init(self, dim):
        GaussianNodes.__init__(self, dim, self.initial_covariance)
        self.dim_ = dim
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
            ll = -0.5 * d2 - self.half_logdet()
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
