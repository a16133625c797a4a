"""Batch SFA references (plain ``scipy.linalg.eigh``), against which the
incremental estimators are tested (tests/test_inc_ksfa.py) and timed
(bench/).
"""

from __future__ import annotations

import numpy as np
import scipy.linalg


def batch_linear_sfa(X, n_components):
    """Batch linear SFA: the generalised problem Cdot w = lambda C w."""
    C = np.cov(X.T, bias=True)
    dX = np.diff(X, axis=0)
    Cdot = np.cov(dX.T, bias=True)
    _, W = scipy.linalg.eigh(Cdot, C)
    W = W[:, :n_components]
    return (X - X.mean(0)) @ W


def batch_kernel_sfa(X, gamma, n_components, whiten_tol):
    """Batch kernel SFA (Eq 8): kernel PCA whitening of the centred kernel
    matrix of every frame, then the eigenvectors of the whitened derivative
    covariance."""
    n = len(X)
    sq = np.sum(X * X, axis=1)
    d2 = np.maximum(sq[:, None] + sq[None] - 2 * X @ X.T, 0.0)
    K = np.exp(-gamma * d2)
    H = np.eye(n) - 1.0 / n
    lam, P = scipy.linalg.eigh(H @ K @ H)
    lam, P = lam[::-1], P[:, ::-1]
    keep = lam > whiten_tol ** 2 * lam[0]
    Y = np.sqrt(n) * P[:, keep]                 # whitened kPCA projections
    dY = np.diff(Y, axis=0)
    Cdot = np.cov(dY.T, bias=True)
    _, R = scipy.linalg.eigh(Cdot)
    return Y @ R[:, :n_components]
