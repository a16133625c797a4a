"""TGAR-HMM (Eqs 14-22, Algorithm 1) and F5's repertoire of motor classes.

``TGARHMM`` is one motion primitive's model: a TGARM grows its structure
(a state per node, Eqs 14-18) and the HMM's prior and transitions are
re-estimated by Baum-Welch on each observed sequence (Eqs 19-20) and
averaged over the sequences seen (Eqs 21-22). The emissions are the map's
Gaussians (m = xi, C = Gamma), not learned by EM.

Structure rules (paper_notes.md): a new state gets prior pi0 and
self-transition a0, a new edge (i, j) gets a0, and rows are renormalised.
The model is left-to-right with self-loops: each state keeps the mean
phase (time / duration) at which it wins, and only transitions to states
of equal or later phase are kept. The model also keeps where its
sequences end (end counts, smoothed), so a sequence that stops halfway
along a primitive, or runs it backwards, is unlikely under it.

``MotorClasses`` (F5) holds one TGARHMM per motor class. A new segment
joins the class under which its Viterbi path resonates best: its score is
the match (Eq 15) of the segment's frames with the states of their
path, the path constrained to start where the class starts and end where
it ends (the geometric mean over frames), and its first and last frames
must pass vigilance against the class's first and last states. A score
below ``class_match`` founds a new class. Classes never
share nodes, so learning one never disturbs another.
"""

from __future__ import annotations

import heapq

import numpy as np

from mns_drake.learning.hmm import baum_welch_step, forward_backward, viterbi
from mns_drake.learning.tgarm import TGARM

_LOG0 = -1e300
# How much earlier (in phase, 0..1) a state may be and still be entered.
_PHASE_MARGIN = 0.05


def _log(x):
    with np.errstate(divide="ignore"):
        return np.where(x > 0, np.log(np.maximum(x, 1e-300)), _LOG0)


class TGARHMM:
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
    def n_states_(self) -> int:
        return self.map_.n_nodes_ if hasattr(self, "map_") else 0

    def _grow(self, winners, T):
        """New nodes become states, new edges transitions (left to right)."""
        n_old, n = len(self.startprob_), self.n_states_
        phases = np.arange(T) / max(T - 1, 1)
        for j in range(n_old, n):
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

    def log_emissions(self, O) -> np.ndarray:
        """log b_j(O_t) for every frame and state (T x n)."""
        return self.map_.log_likelihoods(np.atleast_2d(O))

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
        log_b[-1] += _log(np.eye(self.n_states_)[winners[-1]])
        pi_new, A_new, _ = baum_welch_step(log_b, self.startprob_,
                                           self.transmat_)
        Np = self.n_sequences_
        self.transmat_ = (A_new + (Np - 1) * self.transmat_) / Np
        self.startprob_ = (pi_new + (Np - 1) * self.startprob_) / Np
        self.transmat_ /= self.transmat_.sum(axis=1, keepdims=True)
        self.startprob_ /= self.startprob_.sum()
        return self

    def score(self, O) -> float:
        """log P(O | lambda), ending where the model's sequences end."""
        log_b = self.log_emissions(np.atleast_2d(O))
        log_b[-1] += _log(self.endprob_)
        return forward_backward(log_b, self.startprob_,
                                self.transmat_).log_likelihood

    def decode(self, O, *, partial: bool = False):
        """Viterbi path and its log prob, constrained to start in a state
        where the model's training sequences started and (unless
        ``partial``: O is the beginning of a primitive still under way) to
        end in one where they ended (the prior pi weighs the starts)."""
        log_b = self.log_emissions(np.atleast_2d(O))
        if not partial:
            log_b[-1] += np.where(self.end_counts_ > 0,
                                  _log(self.endprob_), _LOG0)
        log_pi = np.where(self.start_counts_ > 0,
                          _log(np.maximum(self.startprob_, 1e-12)), _LOG0)
        return viterbi(log_b, log_pi, _log(self.transmat_))

    def resonance(self, O, *, partial: bool = False) -> float:
        """The match (Eq 15) of the frames with their Viterbi states, as the
        geometric mean over frames, exp(-1/2 mean d_M^2): one frame far from
        its state weighs more than in an arithmetic mean. 0 if no path
        exists, or if the first or last frame fails the vigilance test
        against its state under Y (a raise to 90 deg is not the first half
        of a raise to 180). With ``partial``, O is a primitive's beginning:
        its path may end anywhere and its last frame is not tested."""
        O = np.atleast_2d(np.asarray(O, float))
        path, logp = self.decode(O, partial=partial)
        if logp <= _LOG0 / 2:
            return 0.0
        means, chol = self.map_.means_[path], self.map_.cholesky_[path]
        # The ends must resonate with the states they decode to, under the
        # initial covariance Y (a node's own covariance may be far tighter
        # than a few frames' error in where a segment was cut).
        Y_inv = np.linalg.inv(self.map_.Y_)
        ends = ((O[0], means[0]),) if partial else \
            ((O[0], means[0]), (O[-1], means[-1]))
        for o, m in ends:
            if np.exp(-0.5 * (o - m) @ Y_inv @ (o - m)) < self.vigilance:
                return 0.0
        y = np.linalg.solve(chol, (O - means)[..., None])[..., 0]
        return float(np.exp(-0.5 * np.mean(np.sum(y * y, axis=1))))

    def state_path(self, start=None, goal=None) -> list[int]:
        """The most likely path through the transition graph from ``start``
        (default: the likeliest first state) to ``goal`` (default: the
        likeliest last state): Dijkstra on -log a_ij."""
        start = int(np.argmax(self.startprob_)) if start is None else start
        goal = int(np.argmax(self.endprob_)) if goal is None else goal
        cost = -_log(self.transmat_)
        best, previous = {start: 0.0}, {}
        queue = [(0.0, start)]
        while queue:
            c, i = heapq.heappop(queue)
            if i == goal:
                break
            if c > best.get(i, np.inf):
                continue
            for j in np.flatnonzero(self.transmat_[i] > 0):
                if j == i:
                    continue
                cj = c + cost[i, j]
                if cj < best.get(j, np.inf):
                    best[j], previous[j] = cj, i
                    heapq.heappush(queue, (cj, int(j)))
        if goal not in best:
            return [start]
        path = [goal]
        while path[-1] != start:
            path.append(previous[path[-1]])
        return path[::-1]

    def generate(self, n_frames: int, start=None, goal=None) -> np.ndarray:
        """A trajectory of ``n_frames`` frames along the most likely state
        path, each state held for its expected duration 1 / (1 - a_ii),
        node means joined linearly and the whole stretched to n_frames.
        The last state, where sequences end, has no exit (a_ii = 1): its
        duration is its mean occupancy per training sequence instead, and
        no state is held longer than the longest mean occupancy."""
        path = self.state_path(start, goal)
        occupancy = self._phase_count / max(self.n_sequences_, 1)
        stay = np.array([min(1.0 / max(1.0 - self.transmat_[i, i], 1e-12),
                             occupancy.max()) if i != path[-1]
                         else occupancy[i] for i in path])
        # Each state's mean is reached at the middle of its stay.
        t = np.cumsum(stay) - stay / 2
        t = (t - t[0]) / max(t[-1] - t[0], 1e-12)
        means = self.map_.means_[path]
        s = np.linspace(0, 1, n_frames)
        if len(path) == 1:
            return np.repeat(means, n_frames, axis=0)
        return np.column_stack([np.interp(s, t, means[:, k])
                                for k in range(means.shape[1])])


def best_resonance(models: dict, O, *, partial: bool = False
                   ) -> tuple[object, float]:
    """(key, resonance) of the model under which sequence O resonates best
    (``TGARHMM.resonance``); (None, 0.0) with no models."""
    scores = {key: m.resonance(O, partial=partial)
              for key, m in models.items()}
    if not scores:
        return None, 0.0
    key = max(scores, key=scores.get)
    return key, scores[key]


class MotorClasses:
    """F5's repertoire: one TGAR-HMM per motor class (see the module).

    Parameters
    ----------
    class_match : the resonance a segment needs to join a class.
    model : "tgar_hmm" (the paper) or "fixed_hmm" (the ablation,
        ``learning/fixed_hmm.py``, with ``n_states`` states).
    The rest are those of ``TGARHMM``.

    Attributes
    ----------
    classes_ : list of TGARHMM. segment_classes_ : the class of each
    segment learned, in order.
    """

    def __init__(self, *, vigilance=0.85, initial_covariance=0.3,
                 covariance_floor=1e-4, pi0=0.1, a0=0.1, class_match=0.3,
                 model="tgar_hmm", n_states=10):
        if model not in ("tgar_hmm", "fixed_hmm"):
            raise ValueError(f"model must be 'tgar_hmm' or 'fixed_hmm', "
                             f"not {model!r}")
        self.model = model
        self.n_states = n_states
        self.vigilance = vigilance
        self.initial_covariance = initial_covariance
        self.covariance_floor = covariance_floor
        self.pi0 = pi0
        self.a0 = a0
        self.class_match = class_match
        self.classes_ = []
        self.segment_classes_ = []

    def _new_model(self) -> TGARHMM:
        params = dict(vigilance=self.vigilance,
                      initial_covariance=self.initial_covariance,
                      covariance_floor=self.covariance_floor, pi0=self.pi0,
                      a0=self.a0)
        if getattr(self, "model", "tgar_hmm") == "fixed_hmm":
            # Imported here: fixed_hmm builds on this module.
            from mns_drake.learning.fixed_hmm import FixedHMM
            return FixedHMM(n_states=self.n_states, **params)
        return TGARHMM(**params)

    def classify(self, O) -> tuple[int, float]:
        """(class, resonance) of a segment; class -1 if none resonates."""
        O = np.atleast_2d(np.asarray(O, float))
        c, score = best_resonance(dict(enumerate(self.classes_)), O)
        if c is None or score < self.class_match:
            return -1, score
        return c, score

    def learn_segment(self, O) -> int:
        """Learns one segment into its class (or a new one); returns it."""
        O = np.atleast_2d(np.asarray(O, float))
        if not np.all(np.isfinite(O)) or len(O) < 2:
            raise ValueError("learn_segment: a segment needs >= 2 finite "
                             "frames")
        c, _ = self.classify(O)
        if c < 0:
            self.classes_.append(self._new_model())
            c = len(self.classes_) - 1
        self.classes_[c].partial_fit(O)
        self.segment_classes_.append(c)
        return c

    @property
    def n_nodes_(self) -> int:
        return sum(m.n_states_ for m in self.classes_)

    @property
    def n_samples_seen_(self) -> int:
        return sum(m.n_samples_seen_ for m in self.classes_)

    def compression_ratio(self) -> float:
        """CR = samples / nodes (Eq 25)."""
        return self.n_samples_seen_ / max(self.n_nodes_, 1)

    def generalization_error(self) -> float:
        """Mean distance of the samples learned to their winning nodes."""
        total = sum(m.distance_sum_ for m in self.classes_)
        return total / max(self.n_samples_seen_, 1)
