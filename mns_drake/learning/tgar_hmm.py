"""TGAR-HMM (Eqs 14-22, Algorithm 1): one motion primitive's model.

``TGARHMM`` is one motion primitive's model: a TGARM grows its structure
(a state per node, Eqs 14-18) and the HMM's prior and transitions are
re-estimated by Baum-Welch on each observed sequence (Eqs 19-20) and
averaged over the sequences seen (Eqs 21-22). The emissions are the map's
Gaussians (m = xi, C = Gamma), not learned by EM.

Structure rules (docs/paper_readings.md): a new state gets prior pi0 and
self-transition a0, a new edge (i, j) gets a0, and rows are renormalised.
The model is left-to-right with self-loops: each state keeps the mean
phase (time / duration) at which it wins, and only transitions to states
of equal or later phase are kept. The model also keeps where its
sequences end (end counts, smoothed), so a sequence that stops halfway
along a primitive, or runs it backwards, is unlikely under it.

Decoding, resonance and generation: ``hmm.LeftToRightHMM``; F5's
repertoire of classes: ``motor_classes.py``.
"""

from __future__ import annotations

import numpy as np

from mns_drake.learning.hmm import LeftToRightHMM, baum_welch_step, safe_log
from mns_drake.learning.tgarm import TGARM

# How much earlier (in phase, 0..1) a state may be and still be entered.
_PHASE_MARGIN = 0.05


class TGARHMM(LeftToRightHMM):
    """One primitive's TGAR-HMM.

    Parameters
    ----------
    vigilance, initial_covariance, covariance_floor : of the TGARM.
    pi0, a0 : prior and transition probabilities given to new states and
        edges.

    Attributes
    ----------
    map_ : the TGARM. startprob_ (n), transmat_ (n x n), endprob_ (n),
    phase_ (n): mean phase of each state. n_sequences_ : N_p of Eqs 21-22.
    """

    def __init__(self, *, vigilance=0.85, initial_covariance=0.3,
                 covariance_floor=1e-4, pi0=0.1, a0=0.1):
        self.vigilance = vigilance
        self.initial_covariance = initial_covariance
        self.covariance_floor = covariance_floor
        self.pi0 = pi0
        self.a0 = a0

    @property
    def gaussians(self) -> TGARM:
        """The states' Gaussians: the TGARM's nodes."""
        return self.map_

    def _grow(self, winners, T):
        """New nodes become states, new edges transitions (left to right)."""
        n_old, n = len(self.startprob_), self.n_states_
        phases = np.arange(T) / max(T - 1, 1)
        for _ in range(n_old, n):
            self._phase_sum = np.r_[self._phase_sum, 0.0]
            self._phase_count = np.r_[self._phase_count, 0]
        np.add.at(self._phase_sum, winners, phases)
        np.add.at(self._phase_count, winners, 1)
        self.phase_ = self._phase_sum / np.maximum(self._phase_count, 1)
        self.startprob_ = np.r_[self.startprob_, np.full(n - n_old, self.pi0)]
        A = np.zeros((n, n))
        A[:n_old, :n_old] = self.transmat_
        for j in range(n_old, n):
            A[j, j] = self.a0
        edges = np.argwhere(self.map_.edges_ > 0)
        for i, j in edges:
            if A[i, j] == 0:
                A[i, j] = self.a0
        # Left to right: no transition to a state of clearly earlier phase
        # (the margin tolerates jitter between neighbouring nodes).
        A[self.phase_[None, :] < self.phase_[:, None] - _PHASE_MARGIN] = 0.0
        A[np.arange(n), np.arange(n)] = np.maximum(np.diag(A), self.a0 * 1e-3)
        self.transmat_ = A / A.sum(axis=1, keepdims=True)
        self.startprob_ /= self.startprob_.sum()
        self.end_counts_ = np.r_[self.end_counts_, np.zeros(n - n_old)]
        self.end_counts_[winners[-1]] += 1
        self.endprob_ = self.end_counts_ / self.end_counts_.sum()
        self.start_counts_ = np.r_[self.start_counts_, np.zeros(n - n_old)]
        self.start_counts_[winners[0]] += 1

    def partial_fit(self, O):
        """Learns one observed sequence (rows: frames)."""
        O = np.atleast_2d(np.asarray(O, float))
        if not np.all(np.isfinite(O)):
            raise ValueError("partial_fit: the sequence holds NaN or "
                             "infinite values")
        if not hasattr(self, "map_"):
            self.map_ = TGARM(vigilance=self.vigilance,
                              initial_covariance=self.initial_covariance,
                              covariance_floor=self.covariance_floor)
            self.startprob_ = np.zeros(0)
            self.transmat_ = np.zeros((0, 0))
            self.end_counts_ = np.zeros(0)
            self.start_counts_ = np.zeros(0)
            self._phase_sum = np.zeros(0)
            self._phase_count = np.zeros(0, int)
            self.n_sequences_ = 0
            self.n_samples_seen_ = 0
            self.distance_sum_ = 0.0
        winners = self.map_.learn_sequence(O)
        self._grow(winners, len(O))
        self.n_sequences_ += 1
        self.n_samples_seen_ += len(O)
        self.distance_sum_ += float(np.sum(
            np.linalg.norm(O - self.map_.means_[winners], axis=1)))
        # Eqs 19-20 on this sequence, then Eqs 21-22 over all N_p. The
        # sequence is known to end in its last winner's state.
        log_b = self.log_emissions(O)
        log_b[-1] += safe_log(np.eye(self.n_states_)[winners[-1]])
        pi_new, A_new, _ = baum_welch_step(log_b, self.startprob_,
                                           self.transmat_)
        Np = self.n_sequences_
        self.transmat_ = (A_new + (Np - 1) * self.transmat_) / Np
        self.startprob_ = (pi_new + (Np - 1) * self.startprob_) / Np
        self.transmat_ /= self.transmat_.sum(axis=1, keepdims=True)
        self.startprob_ /= self.startprob_.sum()
        return self
