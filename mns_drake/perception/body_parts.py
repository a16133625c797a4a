"""A body-part input for STSp's view-tolerant features.

From 22.5 degrees off a trained camera every pixel of STSp's frame moves,
while what tells one raise from another (where the arm is against the
torso) changes much less: measured on the demonstrator posed along each
raise (docs/view_invariance.md, "Body parts"), the frames of v7 and of v1
differ by 3.9 median motions, the front and side raises of one arm by 0.35
on v7. Seen as the centroids of the demonstrator's body parts in the
camera's label image (an ideal part detector: Drake's label image gives
each pixel the body it shows), torso-centred, scaled by the torso-head
distance and turned so that the head is up, the view changes them by 2.3
median motions and the pairs lie 0.8-1.0 apart. That is the body-centred
input the issue's second lever asks for, one step further (distance,
framing and roll gone by construction, as for 2-D pose in cross-view
action recognition).

A part the camera does not show (the far arm behind the torso) takes its
parent's centroid (forearm -> upper arm -> torso), so the vector keeps its
length and a hidden part reads as folded onto the visible one.
Pure numpy.
"""

from __future__ import annotations

import functools

import numpy as np

# The parts, the first the torso (the origin) and the second the head
# (the scale and the up direction); each later part's parent is the part
# its centroid falls back on when it is hidden.
PARTS = ("torso", "head", "l_upper_arm", "l_forearm", "r_upper_arm",
         "r_forearm")
PARENT = {"head": "torso", "l_upper_arm": "torso", "l_forearm": "l_upper_arm",
          "r_upper_arm": "torso", "r_forearm": "r_upper_arm"}
# Values of the vector: (x, y) of each part but the torso.
SIZE = 2 * (len(PARTS) - 1)


def part_centroids(labels: np.ndarray, part_labels) -> np.ndarray | None:
    """(len(PARTS), 2) image centroids (column, row) of the parts whose
    label-image values are ``part_labels`` (in PARTS order), hidden parts
    at their parent's; None when the torso or the head is not in view."""
    labels = np.ascontiguousarray(labels, np.int16)   # Drake's labels
    # One pass over the image, then over the parts' pixels alone: a pass
    # per part would be paid again by every camera of every view-tolerant
    # channel, every frame.
    part = _lookup(tuple(int(v) for v in part_labels))[
        labels.reshape(-1).view(np.uint16)]
    pixels = np.flatnonzero(part < len(PARTS))
    cols = labels.shape[1]
    return centroids_of(pixels // cols, pixels % cols, part[pixels])


def detected_centroids(part_map: np.ndarray, min_pixels: int = 1
                       ) -> np.ndarray | None:
    """``part_centroids`` of a detector's part map (each pixel the index
    of its part in PARTS; any other value is no part; see
    ``centroids_of``)."""
    part_map = np.asarray(part_map)
    rows, cols = np.nonzero((part_map >= 0) & (part_map < len(PARTS)))
    return centroids_of(rows, cols, part_map[rows, cols], min_pixels)


def centroids_of(rows: np.ndarray, cols: np.ndarray, parts: np.ndarray,
                 min_pixels: int = 1) -> np.ndarray | None:
    """``part_centroids`` of the pixels (rows, cols) showing ``parts``
    (indices in PARTS; any other value is no part): a part of under
    ``min_pixels`` pixels counts as hidden (a detector's stray pixels are
    not a part in view)."""
    k = len(PARTS)
    parts = np.asarray(parts, np.intp)
    mine = (parts >= 0) & (parts < k)
    part, rows, cols = parts[mine], rows[mine], cols[mine]
    counts = np.bincount(part, minlength=k)
    counts[counts < min_pixels] = 0
    sums = np.stack([np.bincount(part, weights=cols, minlength=k),
                     np.bincount(part, weights=rows, minlength=k)], axis=1)
    if counts[0] == 0 or counts[1] == 0:
        return None
    centroids = sums / np.maximum(counts, 1)[:, None]
    for i, name in enumerate(PARTS[2:], start=2):     # parents come first
        if counts[i] == 0:
            centroids[i] = centroids[PARTS.index(PARENT[name])]
    return centroids


@functools.lru_cache(maxsize=8)
def _lookup(part_labels: tuple) -> np.ndarray:
    """Part index (len(PARTS): none) of every 16-bit label value."""
    table = np.full(1 << 16, len(PARTS), np.intp)
    table[np.asarray(part_labels, np.int64) & 0xFFFF] = np.arange(
        len(part_labels))
    return table


def body_part_vector(labels: np.ndarray, part_labels) -> np.ndarray | None:
    """The body-centred part vector (SIZE values) of a label image (see
    ``centred_vector``); None when the torso or the head is not in
    view."""
    return centred_vector(part_centroids(labels, part_labels))


def centred_vector(c: np.ndarray | None) -> np.ndarray | None:
    """The body-centred part vector (SIZE values) of the parts' centroids
    ``c``: each part's centroid less the torso's, in units of the
    torso-head distance, turned so that the head points up (image -y);
    None when there are none or the head sits on the torso."""
    if c is None:
        return None
    c = c - c[0]
    up = c[1]
    scale = float(np.hypot(*up))
    if scale == 0.0:
        return None
    # The rotation taking the torso-to-head direction onto (0, -1).
    sin, cos = -up[0] / scale, -up[1] / scale
    R = np.array([[cos, -sin], [sin, cos]])
    return ((c[1:] @ R.T) / scale).ravel()
