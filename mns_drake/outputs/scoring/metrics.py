"""The paper's metrics, made precise (docs/design.md, "Metrics").

Pure numpy. Segments are (start, end) frame pairs, inclusive.
"""

from __future__ import annotations

import numpy as np


def _match(true, found, tolerance):
    """Greedy one-to-one matching of boundaries within ``tolerance``,
    closest pairs first; returns the number matched."""
    pairs = sorted((abs(t - f), i, j) for i, t in enumerate(true)
                   for j, f in enumerate(found) if abs(t - f) <= tolerance)
    used_t, used_f = set(), set()
    for _, i, j in pairs:
        if i not in used_t and j not in used_f:
            used_t.add(i)
            used_f.add(j)
    return len(used_t)


def segmentation_scores(true_segments, found_segments, *, tolerance=3):
    """Scores found primitives against the true ones.

    For each true primitive [s, e] of length L = e - s + 1 and the found
    start (end) nearest to s (e): start accuracy 100 (1 - |s_hat - s| / L),
    end accuracy likewise, clipped at 0 (nothing found scores 0). Boundary
    precision, recall and F1: starts matched to starts and ends to ends,
    one to one within +/- ``tolerance`` frames. Mean absolute boundary
    error: frames from each true boundary to the nearest found one.

    Returns a dict with per-primitive accuracies (lists, in the order of
    ``true_segments``) and the pooled precision, recall, F1 and error.
    """
    true_s = [s for s, _ in true_segments]
    true_e = [e for _, e in true_segments]
    found_s = np.array([s for s, _ in found_segments], float)
    found_e = np.array([e for _, e in found_segments], float)
    start_acc, end_acc, errors = [], [], []
    for s, e in true_segments:
        L = e - s + 1
        for boundary, found, acc in ((s, found_s, start_acc),
                                     (e, found_e, end_acc)):
            if len(found):
                err = float(np.min(np.abs(found - boundary)))
                errors.append(err)
                acc.append(max(0.0, 100.0 * (1 - err / L)))
            else:
                errors.append(float(L))
                acc.append(0.0)
    matched = (_match(true_s, list(found_s), tolerance)
               + _match(true_e, list(found_e), tolerance))
    n_true, n_found = 2 * len(true_segments), 2 * len(found_segments)
    precision = matched / n_found if n_found else 0.0
    recall = matched / n_true if n_true else 0.0
    f1 = (2 * precision * recall / (precision + recall)
          if precision + recall else 0.0)
    return {"start_accuracy_pct": start_acc, "end_accuracy_pct": end_acc,
            "precision": precision, "recall": recall, "boundary_f1": f1,
            "mean_abs_error_frames": float(np.mean(errors)) if errors
            else 0.0}


def dtw_path(a, b):
    """The dynamic-time-warping alignment of sequences a (n x d) and b
    (m x d) under the Euclidean frame distance: a list of (i, j) pairs."""
    a, b = np.atleast_2d(a), np.atleast_2d(b)
    cost = np.linalg.norm(a[:, None] - b[None], axis=2)
    n, m = cost.shape
    acc = np.full((n + 1, m + 1), np.inf)
    acc[0, 0] = 0.0
    for i in range(1, n + 1):
        for j in range(1, m + 1):
            acc[i, j] = cost[i - 1, j - 1] + min(acc[i - 1, j],
                                                 acc[i, j - 1],
                                                 acc[i - 1, j - 1])
    path, i, j = [], n, m
    while i > 0 and j > 0:
        path.append((i - 1, j - 1))
        step = np.argmin([acc[i - 1, j - 1], acc[i - 1, j], acc[i, j - 1]])
        i, j = (i - 1, j - 1) if step == 0 else (i - 1, j) if step == 1 \
            else (i, j - 1)
    return path[::-1]


def aligned_rms(a, b) -> float:
    """Joint RMS error between two trajectories after time alignment (DTW):
    the root mean square of a_i - b_j over the aligned pairs."""
    pairs = dtw_path(a, b)
    diff = np.array([np.asarray(a)[i] - np.asarray(b)[j] for i, j in pairs])
    return float(np.sqrt(np.mean(diff ** 2)))
