"""Scaled forward-backward, Baum-Welch re-estimation and Viterbi (Eqs 19-20).

The model is given by its log emission probabilities log b_j(O_t) (T x n),
its prior pi and its transition matrix A. alpha and beta are scaled per
frame (Rabiner 1989, sec. V.A) so sequences of any length neither under-
nor overflow; log b is shifted by its per-frame maximum before
exponentiating for the same reason.
"""

from __future__ import annotations

import dataclasses

import numpy as np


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
