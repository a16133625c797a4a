"""A fixed-size HMM trained by batch Baum-Welch: the ablation of TGAR-HMM.

``FixedHMM`` has ``n_states`` left-to-right Gaussian states, whatever the
primitive. Each new sequence is stored and the whole model re-trained on
all sequences seen: states initialised by cutting each sequence into
``n_states`` equal parts, then ``n_iter`` Baum-Welch iterations (Eqs
19-20 on every sequence at once, with the Gaussian emissions re-estimated
too, as a plain HMM would). It keeps the attributes TGARHMM's decoding,
resonance and generation read (``map_``, the start/end counts, the state
occupancy), so ``MotorClasses`` uses it in TGARHMM's place.

What the ablation removes: the structure grown by vigilance (a state per
region of the data) and the incremental update (the cost of learning grows
with every sequence stored).
"""

from __future__ import annotations

import numpy as np

from mns_drake.learning.hmm import forward_backward
from mns_drake.learning.tgar_hmm import TGARHMM
from mns_drake.learning.tgarm import TGARM


class FixedHMM(TGARHMM):
    """Parameters: ``n_states``, ``n_iter``; ``vigilance`` and
    ``initial_covariance`` set the resonance's end tests as in TGARHMM;
    ``covariance_floor`` is added to every state's covariance."""

    def __init__(self, *, n_states=10, n_iter=15, vigilance=0.85,
                 initial_covariance=0.3, covariance_floor=1e-4, pi0=0.1,
                 a0=0.1):
        super().__init__(vigilance=vigilance,
                         initial_covariance=initial_covariance,
                         covariance_floor=covariance_floor, pi0=pi0, a0=a0)
        self.n_states = n_states
        self.n_iter = n_iter

    def partial_fit(self, O):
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
        covariances = covariances + self.covariance_floor * np.eye(dim)
        self.map_.means_ = means
        self.map_.covariances_ = covariances
        self.map_.cholesky_ = np.linalg.cholesky(covariances)

    def _fit(self):
        K, seqs = self.n_states, self.sequences_
        dim = seqs[0].shape[1]
        self.map_ = TGARM(vigilance=self.vigilance,
                          initial_covariance=self.initial_covariance,
                          covariance_floor=self.covariance_floor)
        self.map_._init(dim)
        # Equal parts of every sequence start the states (a part no
        # sequence is long enough to fill starts from all the frames).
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
        pi = np.eye(K)[0]
        for _ in range(self.n_iter):
            xi, g_sum = np.zeros((K, K)), np.zeros(K)
            m_sum, c_sum = np.zeros((K, dim)), np.zeros((K, dim, dim))
            posteriors = []
            for O in seqs:
                log_b = self.log_emissions(O)
                log_b[-1] += np.log(np.eye(K)[-1] + 1e-300)
                post = forward_backward(log_b, pi, A)
                if not np.isfinite(post.log_likelihood):
                    continue
                posteriors.append((O, post.gamma))
                xi += post.xi_sum
            if not posteriors:
                break
            visits = xi.sum(axis=1, keepdims=True)
            A = np.where(visits > 0, xi / np.maximum(visits, 1e-300), A)
            for O, gamma in posteriors:
                g_sum += gamma.sum(axis=0)
                m_sum += gamma.T @ O
            means = m_sum / np.maximum(g_sum, 1e-12)[:, None]
            for O, gamma in posteriors:
                for k in range(K):
                    d = O - means[k]
                    c_sum[k] += (gamma[:, k, None] * d).T @ d
            covariances = c_sum / np.maximum(g_sum, 1e-12)[:, None, None]
            self._set_emissions(means, covariances)
        self.transmat_ = A / A.sum(axis=1, keepdims=True)
        self.startprob_ = pi
        N = len(seqs)
        self.start_counts_ = np.eye(K)[0] * N
        self.end_counts_ = np.eye(K)[-1] * N
        self.endprob_ = self.end_counts_ / N
        self.n_sequences_ = N
        self.n_samples_seen_ = sum(len(O) for O in seqs)
        self.map_.counts_ = np.zeros(K, int)
        self.map_.edges_ = (self.transmat_ > 0).astype(int)
        self.map_.n_samples_seen_ = self.n_samples_seen_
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
                O - self.map_.means_[path], axis=1)))
        self.map_.counts_ = self._phase_count.copy()
        self.phase_ = self._phase_sum / np.maximum(self._phase_count, 1)
