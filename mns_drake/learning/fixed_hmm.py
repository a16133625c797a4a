"""A fixed-size HMM trained by batch Baum-Welch: the ablation of TGAR-HMM.

``FixedHMM`` has ``n_states`` left-to-right Gaussian states, whatever the
primitive. Each new sequence is stored and the whole model re-trained on
all sequences seen: states initialised by cutting each sequence into
``n_states`` equal parts, then Baum-Welch (Eqs 19-20 on every sequence at
once, the Gaussian emissions re-estimated too, as a plain HMM would) in E
and M steps until the log-likelihood gains less than ``tol`` or after
``n_iter`` iterations (hmmlearn's ``GaussianHMM.fit`` loop). Decoding,
resonance and generation are ``LeftToRightHMM``'s, as for TGAR-HMM.

What the ablation removes: the structure grown by vigilance (a state per
region of the data) and the incremental update (the cost of learning grows
with every sequence stored).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from mns_drake.learning.gaussians import GaussianNodes
from mns_drake.learning.hmm import LeftToRightHMM, forward_backward


@dataclasses.dataclass
class _Statistics:
    """The E step's expected counts over every sequence."""
    log_likelihood: float
    xi: np.ndarray              # n x n, expected transitions
    gamma: list                 # per sequence: (O, T x n occupancies)


class FixedHMM(LeftToRightHMM):
    """Parameters: ``n_states``, ``n_iter`` (at most), ``tol`` (the
    log-likelihood gain below which Baum-Welch stops); ``vigilance`` and
    ``initial_covariance`` set the resonance's end tests as in TGARHMM;
    ``covariance_floor`` is added to every state's covariance.

    Attributes: ``states_`` (GaussianNodes), startprob_, transmat_,
    endprob_, ``n_iter_`` (M steps of the last fit), ``log_likelihoods_``
    (log P(sequences) before each), ``sequences_``.
    """

    def __init__(self, *, n_states=10, n_iter=15, tol=1e-2, vigilance=0.85,
                 initial_covariance=0.3, covariance_floor=1e-4):
        self.n_states = n_states
        self.n_iter = n_iter
        self.tol = tol
        self.vigilance = vigilance
        self.initial_covariance = initial_covariance
        self.covariance_floor = covariance_floor

    @property
    def gaussians(self) -> GaussianNodes:
        return self.states_

    def partial_fit(self, O):
        """Stores sequence O and re-trains on every sequence stored."""
        O = np.atleast_2d(np.asarray(O, float))
        if not np.all(np.isfinite(O)):
            raise ValueError("partial_fit: the sequence holds NaN or "
                             "infinite values")
        if not hasattr(self, "sequences_"):
            self.sequences_ = []
        self.sequences_.append(O)
        self._fit()
        return self

    def _set_emissions(self, means, covariances):
        dim = means.shape[1]
        self.states_.set(means, covariances
                         + self.covariance_floor * np.eye(dim))

    def _initialise(self):
        """Equal parts of every sequence start the states (a part no
        sequence is long enough to fill starts from all the frames); each
        state is held for its share of the mean length."""
        K, seqs = self.n_states, self.sequences_
        dim = seqs[0].shape[1]
        self.states_ = GaussianNodes(dim, self.initial_covariance)
        parts = [np.array_split(O, K) for O in seqs]
        means, covariances = np.zeros((K, dim)), np.zeros((K, dim, dim))
        for k in range(K):
            X = np.vstack([p[k] for p in parts])
            if len(X) == 0:
                X = np.vstack(seqs)
            means[k] = X.mean(axis=0)
            covariances[k] = (X - means[k]).T @ (X - means[k]) / len(X)
        self._set_emissions(means, covariances)
        frames_per_state = np.mean([len(O) for O in seqs]) / K
        stay = 1.0 - 1.0 / max(frames_per_state, 1.0 + 1e-6)
        A = np.eye(K) * stay + np.eye(K, k=1) * (1 - stay)
        A[-1, -1] = 1.0
        return np.eye(K)[0], A

    def _e_step(self, pi, A) -> _Statistics | None:
        """Posteriors of every sequence (ending in the last state); None
        if no sequence has a path."""
        K = self.n_states
        stats = _Statistics(0.0, np.zeros((K, K)), [])
        for O in self.sequences_:
            log_b = self.log_emissions(O)
            log_b[-1] += np.log(np.eye(K)[-1] + 1e-300)
            post = forward_backward(log_b, pi, A)
            if not np.isfinite(post.log_likelihood):
                continue
            stats.log_likelihood += post.log_likelihood
            stats.xi += post.xi_sum
            stats.gamma.append((O, post.gamma))
        return stats if stats.gamma else None

    def _m_step(self, stats: _Statistics, A) -> np.ndarray:
        """Eq 19 for the transitions, and the Gaussians re-estimated from
        the occupancies; returns the new transitions."""
        K, dim = self.n_states, self.states_.means_.shape[1]
        visits = stats.xi.sum(axis=1, keepdims=True)
        A = np.where(visits > 0, stats.xi / np.maximum(visits, 1e-300), A)
        g_sum, m_sum = np.zeros(K), np.zeros((K, dim))
        for O, gamma in stats.gamma:
            g_sum += gamma.sum(axis=0)
            m_sum += gamma.T @ O
        means = m_sum / np.maximum(g_sum, 1e-12)[:, None]
        c_sum = np.zeros((K, dim, dim))
        for O, gamma in stats.gamma:
            for k in range(K):
                d = O - means[k]
                c_sum[k] += (gamma[:, k, None] * d).T @ d
        self._set_emissions(means,
                            c_sum / np.maximum(g_sum, 1e-12)[:, None, None])
        return A

    def _fit(self):
        pi, A = self._initialise()
        self.log_likelihoods_ = []
        for _ in range(self.n_iter):
            stats = self._e_step(pi, A)
            if stats is None:
                break
            # Converged: hmmlearn's test, on the gain of the last E step.
            if self.log_likelihoods_ and (stats.log_likelihood
                                          - self.log_likelihoods_[-1]
                                          < self.tol):
                break
            self.log_likelihoods_.append(stats.log_likelihood)
            A = self._m_step(stats, A)
        self.n_iter_ = len(self.log_likelihoods_)
        K, seqs = self.n_states, self.sequences_
        self.transmat_ = A / A.sum(axis=1, keepdims=True)
        self.startprob_ = pi
        N = len(seqs)
        self.start_counts_ = np.eye(K)[0] * N
        self.end_counts_ = np.eye(K)[-1] * N
        self.endprob_ = self.end_counts_ / N
        self.n_sequences_ = N
        self.n_samples_seen_ = sum(len(O) for O in seqs)
        # Occupancy and phase along the Viterbi paths, for generation.
        self._phase_count = np.zeros(K, int)
        self._phase_sum = np.zeros(K)
        self.distance_sum_ = 0.0
        for O in seqs:
            path, _ = self.decode(O)
            np.add.at(self._phase_count, path, 1)
            np.add.at(self._phase_sum, path,
                      np.arange(len(O)) / max(len(O) - 1, 1))
            self.distance_sum_ += float(np.sum(np.linalg.norm(
                O - self.states_.means_[path], axis=1)))
        self.phase_ = self._phase_sum / np.maximum(self._phase_count, 1)
