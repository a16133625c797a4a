"""Scaled forward-backward, Baum-Welch re-estimation and Viterbi (Eqs
19-20), and ``LeftToRightHMM``, the decoding, resonance and generation
F5's primitive models share.

The model is given by its log emission probabilities log b_j(O_t) (T x n),
its prior pi and its transition matrix A. alpha and beta are scaled per
frame (Rabiner 1989, sec. V.A) so sequences of any length neither under-
nor overflow; log b is shifted by its per-frame maximum before
exponentiating for the same reason.
"""

from __future__ import annotations

import dataclasses
import heapq

import numpy as np

from mns_drake.learning.base import Estimator


@dataclasses.dataclass
class Posteriors:
    log_likelihood: float       # log P(O | lambda)
    gamma: np.ndarray           # T x n, P(s_t = i | O)
    xi_sum: np.ndarray          # n x n, sum_t P(s_t = i, s_t+1 = j | O)


def forward_backward(log_b, pi, A) -> Posteriors:
    """Scaled forward-backward pass."""
    T, n = log_b.shape
    shift = log_b.max(axis=1, keepdims=True)
    shift[~np.isfinite(shift)] = 0.0
    b = np.exp(log_b - shift)
    alpha, beta, c = np.zeros((T, n)), np.zeros((T, n)), np.zeros(T)
    a = pi * b[0]
    c[0] = a.sum()
    alpha[0] = a / c[0] if c[0] > 0 else a
    for t in range(1, T):
        a = (alpha[t - 1] @ A) * b[t]
        c[t] = a.sum()
        alpha[t] = a / c[t] if c[t] > 0 else a
    # A scale this small means the sequence has (numerically) no path: the
    # backward pass would overflow dividing by it.
    if np.any(c < 1e-200):
        return Posteriors(-np.inf, np.zeros((T, n)), np.zeros((n, n)))
    beta[T - 1] = 1.0
    xi_sum = np.zeros((n, n))
    # A scaled beta is bounded only where alpha is not (numerically) zero:
    # a state reached with a denormal alpha can overflow it. Such a pass
    # is treated as a sequence with no path too.
    with np.errstate(over="ignore", invalid="ignore"):
        for t in range(T - 2, -1, -1):
            beta[t] = (A @ (b[t + 1] * beta[t + 1])) / c[t + 1]
        gamma = alpha * beta
        for t in range(T - 1):
            xi_sum += A * np.outer(alpha[t], b[t + 1] * beta[t + 1]) / \
                c[t + 1]
    if not (np.all(np.isfinite(gamma)) and np.all(np.isfinite(xi_sum))):
        return Posteriors(-np.inf, np.zeros((T, n)), np.zeros((n, n)))
    return Posteriors(float(np.sum(np.log(c)) + shift.sum()), gamma, xi_sum)


def baum_welch_step(log_b, pi, A) -> tuple[np.ndarray, np.ndarray, float]:
    """One re-estimation of the prior (Eq 20) and transitions (Eq 19) from
    one sequence; emissions stay fixed. Rows of A with no expected visits
    keep their old values. Returns (pi_new, A_new, log-likelihood)."""
    post = forward_backward(log_b, pi, A)
    if not np.isfinite(post.log_likelihood):
        return pi.copy(), A.copy(), post.log_likelihood
    pi_new = post.gamma[0] / post.gamma[0].sum()
    visits = post.xi_sum.sum(axis=1, keepdims=True)
    A_new = np.where(visits > 0, post.xi_sum / np.maximum(visits, 1e-300),
                     A)
    return pi_new, A_new, post.log_likelihood


def viterbi(log_b, log_pi, log_A) -> tuple[np.ndarray, float]:
    """The most likely state path and its log probability (log space)."""
    T, n = log_b.shape
    delta = log_pi + log_b[0]
    back = np.zeros((T, n), int)
    for t in range(1, T):
        scores = delta[:, None] + log_A
        back[t] = np.argmax(scores, axis=0)
        delta = scores[back[t], np.arange(n)] + log_b[t]
    path = np.zeros(T, int)
    path[-1] = int(np.argmax(delta))
    for t in range(T - 1, 0, -1):
        path[t - 1] = back[t, path[t]]
    return path, float(delta[path[-1]])


_LOG0 = -1e300


def safe_log(x):
    """log x, with log 0 a large finite negative (paths through a zero
    probability stay comparable in Viterbi's sums)."""
    with np.errstate(divide="ignore"):
        return np.where(x > 0, np.log(np.maximum(x, 1e-300)), _LOG0)


class LeftToRightHMM(Estimator):
    """What F5's two primitive models share: a left-to-right HMM with
    Gaussian states, decoded (Viterbi), scored by resonance (Eq 15) and
    played back (generation). Subclasses learn it: ``TGARHMM`` (Eqs 14-22)
    and ``FixedHMM`` (batch Baum-Welch, the ablation).

    A subclass provides ``gaussians`` (a ``GaussianNodes``: the states'
    emissions and Y_, under which the ends are tested) and the attributes
    startprob_, transmat_, endprob_, start_counts_, end_counts_ (where its
    sequences started and ended), the per-state occupancy along the
    training paths (``_phase_count``), n_sequences_ and ``vigilance``.
    """

    @property
    def gaussians(self):
        raise NotImplementedError

    @property
    def n_states_(self) -> int:
        return self.gaussians.n_nodes_ if self._fitted() else 0

    def _fitted(self) -> bool:
        return hasattr(self, "startprob_")

    def log_emissions(self, O) -> np.ndarray:
        """log b_j(O_t) for every frame and state (T x n)."""
        return self.gaussians.log_likelihoods(np.atleast_2d(O))

    def decode(self, O, *, partial: bool = False):
        """Viterbi path and its log prob, constrained to start in a state
        where the model's training sequences started and (unless
        ``partial``: O is the beginning of a primitive still under way) to
        end in one where they ended (the prior pi weighs the starts)."""
        log_b = self.log_emissions(np.atleast_2d(O))
        if not partial:
            log_b[-1] += np.where(self.end_counts_ > 0,
                                  safe_log(self.endprob_), _LOG0)
        log_pi = np.where(self.start_counts_ > 0,
                          safe_log(np.maximum(self.startprob_, 1e-12)), _LOG0)
        return viterbi(log_b, log_pi, safe_log(self.transmat_))

    def resonance(self, O, *, partial: bool = False,
                  end_vigilance: float | tuple[float, float] | None = None,
                  path_vigilance: float | None = None) -> float:
        """The match (Eq 15) of the frames with their Viterbi states, as the
        geometric mean over frames, exp(-1/2 mean d_M^2): one frame far from
        its state weighs more than in an arithmetic mean. 0 if no path
        exists, or if the first or last frame fails the vigilance test
        against its state under Y (a raise to 90 deg is not the first half
        of a raise to 180), at ``end_vigilance`` if given, else the model's
        own; a pair (one, other): one end frame must pass ``one`` and both
        ``other`` (a looser test allowed at one end only: where a segment
        was cut moves one end, a primitive never learned often moves both).
        With ``path_vigilance``, the frames must also resonate with
        their states under Y on the whole, exp(-1/2 mean d_Y^2) >= it (the
        vigilance test of Eq 23 taken over the path: a primitive whose ends
        match a class's but whose middle does not is not that class). With
        ``partial``, O is a primitive's beginning: its path may end
        anywhere and its last frame is not tested."""
        O = np.atleast_2d(np.asarray(O, float))
        path, logp = self.decode(O, partial=partial)
        if logp <= _LOG0 / 2:
            return 0.0
        g = self.gaussians
        means, chol = g.means_[path], g.cholesky_[path]
        # The ends must resonate with the states they decode to, under the
        # initial covariance Y (a node's own covariance may be far tighter
        # than a few frames' error in where a segment was cut).
        Y_inv = np.linalg.inv(g.Y_)
        ends = ((O[0], means[0]),) if partial else \
            ((O[0], means[0]), (O[-1], means[-1]))
        rho = self.vigilance if end_vigilance is None else end_vigilance
        one, other = (rho, rho) if np.ndim(rho) == 0 else rho
        match = [np.exp(-0.5 * (o - m) @ Y_inv @ (o - m)) for o, m in ends]
        if min(match) < min(one, other) or max(match) < max(one, other):
            return 0.0
        d = O - means
        if path_vigilance is not None and np.exp(-0.5 * np.mean(
                np.einsum("ti,ij,tj->t", d, Y_inv, d))) < path_vigilance:
            return 0.0
        y = np.linalg.solve(chol, d[..., None])[..., 0]
        return float(np.exp(-0.5 * np.mean(np.sum(y * y, axis=1))))

    def state_path(self, start=None, goal=None) -> list[int]:
        """The most likely path through the transition graph from ``start``
        (default: the likeliest first state) to ``goal`` (default: the
        likeliest last state): Dijkstra on -log a_ij."""
        start = int(np.argmax(self.startprob_)) if start is None else start
        goal = int(np.argmax(self.endprob_)) if goal is None else goal
        cost = -safe_log(self.transmat_)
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
        means = self.gaussians.means_[path]
        s = np.linspace(0, 1, n_frames)
        if len(path) == 1:
            return np.repeat(means, n_frames, axis=0)
        return np.column_stack([np.interp(s, t, means[:, k])
                                for k in range(means.shape[1])])


def best_resonance(models: dict, O, *, partial: bool = False,
                   **tests) -> tuple[object, float]:
    """(key, resonance) of the model under which sequence O resonates best
    (``LeftToRightHMM.resonance``; ``tests``: its ``end_vigilance`` and
    ``path_vigilance``, passed on when given); (None, 0.0) with no
    models."""
    extra = {k: v for k, v in tests.items() if v is not None}
    scores = {key: m.resonance(O, partial=partial, **extra)
              for key, m in models.items()}
    if not scores:
        return None, 0.0
    key = max(scores, key=scores.get)
    return key, scores[key]
