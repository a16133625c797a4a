"""A body-part detector the observer learns from its own body: per-pixel
classification of depth images (Shotton et al. 2011).

Shotton et al. labelled every pixel of a depth image with a body part by a
random forest over depth-difference features, trained on synthetic images
alone. Here the observer is its own synthetic data: while it babbles, a
camera moving about each trained view sees its mirror twin (its own body,
moving its own joints), and Drake's label image of that camera says which
part each pixel shows. The detector learns from those pairs; later phases
read the partner's parts from the depth image alone (no label image, no
colour: a demonstrator in other colours looks the same to it).

The feature of pixel x for an offset pair (u, v) is Shotton's Eq 1, f(x)
= d(x + u / d(x)) - d(x + v / d(x)), offsets in pixel metres, so that a
body farther away (smaller in the image) gives the same features. Pixels
outside the demonstrator (depth off the band about the image centre,
where the cameras fixate its chest, or outside the image) read a depth a
metre behind the demonstrator's centre (Shotton's large constant, made
relative so that a body farther away reads as the same). Training pixels
are augmented with a random in-plane turn and scale of the offsets: the
feature of a pixel of an image turned by theta (a rolled camera) or of a
body s times as large is the feature of the original under offsets turned
by -theta or scaled by s, so the detector learns those at no rendering
cost.

The forest is fitted by scikit-learn and kept as plain arrays (each tree's
children, split features, thresholds and leaf distributions), so a model
file holds no pickle; ``predict`` walks them compiled by Numba, each pixel
reading only the features its path asks for. numpy, Numba and
scikit-learn.
"""

from __future__ import annotations

import copy

import numba
import numpy as np

# What a pixel is that is not one of the detector's parts: another part of
# the demonstrator (its legs, neck, shoulders) is class ``n_parts``; a
# pixel that is not the demonstrator's at all is OUTSIDE in a target map.
OUTSIDE = -1
# How much farther than the demonstrator's centre an off-band or
# off-image probe reads (m): relative, so that the features of a body do
# not change with its distance.
BEHIND_M = 1.0


# The estimator's own default; a scenario's channels take
# viewpoint_variety.detector_frame_stride, which also tells the moving
# camera on which frames to draw the detector's sector (robot/cameras.py,
# MovingViewpoints).
FRAME_STRIDE = 15


def demonstrator_band(depth: np.ndarray, band_m: float) -> tuple:
    """(mask, d0): the pixels within ``band_m`` of d0, the depth at the
    image centre (the median of its central 11 x 11 pixels): the cameras
    fixate the demonstrator's chest, so that is the demonstrator and not
    what stands behind it. All False (d0 NaN) when the centre shows
    nothing."""
    h, w = depth.shape
    centre = depth[h // 2 - 5:h // 2 + 6, w // 2 - 5:w // 2 + 6]
    centre = centre[np.isfinite(centre) & (centre > 0)]
    if centre.size == 0:
        return np.zeros(depth.shape, bool), float("nan")
    d0 = float(np.median(centre))
    with np.errstate(invalid="ignore"):
        return np.isfinite(depth) & (np.abs(depth - d0) < band_m), d0


class BodyPartDetector:
    """Per-pixel body parts from depth, learned from one's own body.

    Parameters
    ----------
    n_parts : the parts told apart (targets 0 .. n_parts - 1; n_parts is
        "another part of the demonstrator").
    n_offsets : offset pairs, the features of a pixel.
    offset_radius : the offsets' half-range (pixel metres: 60 is 75 pixels
        at 0.8 m).
    n_trees, max_depth, min_samples_leaf : the forest's.
    pixels_per_frame : training pixels drawn from each frame learned.
    frame_stride : a channel learns every frame_stride-th frame (its
        caller's rule: ``SlowFeatureSegmenter.learn_parts``).
    min_part_pixels : grid pixels a part needs to count as in view.
    max_samples : training pixels kept (later frames are not learned).
    stride : the detector reads every stride-th pixel each way.
    band_m : ``demonstrator_band``'s half-width.
    max_roll_deg, scale_range : the augmentation (see the module).
    random_state : seeds the offsets, the draws and the forest.

    Attributes
    ----------
    offsets_ : (n_offsets, 2, 2) the pairs (u, v) as (column, row).
    samples_ : list of (features, targets) not yet fitted.
    n_samples_ : training pixels drawn so far.
    trees_ : dict of arrays ``left``, ``right``, ``feature``,
        ``threshold``, ``value`` (trees x nodes; ``value`` trees x nodes x
        classes), None before ``fit``.

    References
    ----------
    Shotton, J. et al. Real-time human pose recognition in parts from
    single depth images. CVPR 2011 (Eq 1: the depth-comparison feature).
    """

    def __init__(self, *, n_parts: int = 6, n_offsets: int = 128,
                 offset_radius: float = 60.0, n_trees: int = 4,
                 max_depth: int = 16, min_samples_leaf: int = 5,
                 pixels_per_frame: int = 200, max_samples: int = 200000,
                 frame_stride: int = FRAME_STRIDE, min_part_pixels: int = 2,
                 stride: int = 4, band_m: float = 0.3,
                 max_roll_deg: float = 15.0,
                 scale_range: tuple = (0.85, 1.18), random_state: int = 0):
        self.n_parts = n_parts
        self.n_offsets = n_offsets
        self.offset_radius = offset_radius
        self.n_trees = n_trees
        self.max_depth = max_depth
        self.min_samples_leaf = min_samples_leaf
        self.pixels_per_frame = pixels_per_frame
        self.frame_stride = frame_stride
        self.min_part_pixels = min_part_pixels
        self.max_samples = max_samples
        self.stride = stride
        self.band_m = band_m
        self.max_roll_deg = max_roll_deg
        self.scale_range = tuple(scale_range)
        self.random_state = random_state
        self.offsets_ = np.random.default_rng(
            [random_state, 0]).uniform(-offset_radius, offset_radius,
                                       (n_offsets, 2, 2))
        # A quarter of the pairs compare with the pixel itself (v = 0).
        self.offsets_[: n_offsets // 4, 1] = 0.0
        self.samples_ = []
        self.n_samples_ = 0
        self.n_frames_ = 0
        self.trees_ = None

    def features(self, depth: np.ndarray, rows: np.ndarray,
                 cols: np.ndarray, band: tuple,
                 offsets: np.ndarray | None = None) -> np.ndarray:
        """(pixels, n_offsets) depth-comparison features (Eq 1) of the
        pixels (rows, cols) of ``depth``; outside ``band``
        (``demonstrator_band``'s mask and d0) a probe reads d0 +
        BEHIND_M."""
        offsets = self.offsets_ if offsets is None else offsets
        return _all_features(*_probes(depth, rows, cols, band),
                             np.ascontiguousarray(offsets, np.float64))

    def partial_fit(self, depth: np.ndarray, targets: np.ndarray
                    ) -> BodyPartDetector:
        """Keeps ``pixels_per_frame`` training pixels of one frame: its
        ``depth`` (metres) and ``targets`` (per pixel a part index, n_parts
        another part of the demonstrator, OUTSIDE not the demonstrator),
        augmented (see the module). The forest is fitted by ``fit``."""
        depth = np.asarray(depth, np.float32)
        targets = np.asarray(targets)
        if depth.shape != targets.shape:
            raise ValueError(f"depth {depth.shape} and targets "
                             f"{targets.shape} differ in shape")
        if self.n_samples_ >= self.max_samples:
            return self
        band = demonstrator_band(depth, self.band_m)
        rows, cols = np.nonzero(band[0])
        if rows.size == 0:
            return self
        rng = np.random.default_rng([self.random_state, 1, self.n_frames_])
        self.n_frames_ += 1
        pick = rng.choice(rows.size, min(self.pixels_per_frame, rows.size),
                          replace=False)
        rows, cols = rows[pick], cols[pick]
        y = targets[rows, cols].astype(np.int64)
        y[y == OUTSIDE] = self.n_parts     # in the band, not a part
        turn = np.radians(rng.uniform(-self.max_roll_deg, self.max_roll_deg))
        size = rng.uniform(*self.scale_range)
        R = np.array([[np.cos(turn), -np.sin(turn)],
                      [np.sin(turn), np.cos(turn)]])
        X = self.features(depth, rows, cols, band,
                          self.offsets_ @ R.T * size)
        # Reassigned, not appended to: copies of the detector share it.
        self.samples_ = self.samples_ + [(X, y.astype(np.int8))]
        self.n_samples_ += len(y)
        return self

    def fit(self) -> BodyPartDetector:
        """Fits the forest on the pixels kept (``partial_fit``); a
        detector without any keeps no forest."""
        from sklearn.ensemble import RandomForestClassifier
        if not self.samples_:
            return self
        X = np.concatenate([s[0] for s in self.samples_])
        y = np.concatenate([s[1] for s in self.samples_])
        forest = RandomForestClassifier(
            n_estimators=self.n_trees, max_depth=self.max_depth,
            min_samples_leaf=self.min_samples_leaf, max_features="sqrt",
            random_state=self.random_state, n_jobs=1).fit(X, y)
        self.trees_ = _tree_arrays(forest, self.n_parts + 1)
        self.samples_ = []
        return self

    def predict(self, depth: np.ndarray) -> tuple:
        """(rows, cols, parts): the demonstrator's pixels of ``depth`` on
        the stride grid and the class of each (0 .. n_parts - 1 a part,
        n_parts another part)."""
        rows, cols, votes = self._votes(depth)
        return rows, cols, np.argmax(votes, axis=1)

    def confidence(self, depth: np.ndarray) -> float:
        """The mean share of the trees' votes that the winning class of
        each of the demonstrator's grid pixels gets (1: every tree sure);
        0 when none is in view. A view unlike the detector's training
        views gets lower shares."""
        _, _, votes = self._votes(depth)
        if len(votes) == 0:
            return 0.0
        return float(np.mean(votes.max(axis=1) / votes.sum(axis=1)))

    def _votes(self, depth: np.ndarray) -> tuple:
        if self.trees_ is None:
            raise ValueError("the detector has not been fitted")
        depth = np.asarray(depth, np.float32)
        band = demonstrator_band(depth, self.band_m)
        s = self.stride
        rows, cols = np.nonzero(band[0][::s, ::s])
        rows, cols = rows * s, cols * s
        if rows.size == 0:
            return rows, cols, np.zeros((0, self.n_parts + 1), np.float32)
        t = self.trees_
        return rows, cols, _forest_votes(
            *_probes(depth, rows, cols, band), self.offsets_, t["left"],
            t["right"], t["feature"], t["threshold"], self._leaf_votes())

    def _leaf_votes(self) -> np.ndarray:
        """The trees' leaf distributions in float32 (kept as float16 in a
        model file), converted once a forest."""
        cached = getattr(self, "_leaves", None)
        if cached is None or cached[0] is not self.trees_:
            cached = (self.trees_, self.trees_["value"].astype(np.float32))
            self._leaves = cached
        return cached[1]

    def part_map(self, depth: np.ndarray) -> np.ndarray:
        """``predict`` as an image of depth's shape: the class of each grid
        pixel of the demonstrator, OUTSIDE elsewhere."""
        rows, cols, parts = self.predict(depth)
        out = np.full(np.shape(depth), OUTSIDE, np.int16)
        out[rows, cols] = parts
        return out

    # Not saved: derived from trees_ when first needed.
    _transient = ("_leaves",)

    def __deepcopy__(self, memo):
        # The arrays are rebound, never written into: a copy may share them.
        return copy.copy(self)


def _tree_arrays(forest, n_classes: int) -> dict:
    """The trees of a fitted scikit-learn forest as padded arrays, each
    leaf's class distribution over all ``n_classes`` (a class the data
    lacked gets none)."""
    trees = [t.tree_ for t in forest.estimators_]
    n = max(t.node_count for t in trees)
    out = {"left": np.full((len(trees), n), -1, np.int32),
           "right": np.full((len(trees), n), -1, np.int32),
           "feature": np.zeros((len(trees), n), np.int16),
           "threshold": np.zeros((len(trees), n), np.float32),
           "value": np.zeros((len(trees), n, n_classes), np.float16)}
    classes = forest.classes_.astype(int)
    for k, t in enumerate(trees):
        m = t.node_count
        out["left"][k, :m] = t.children_left
        out["right"][k, :m] = t.children_right
        out["feature"][k, :m] = np.maximum(t.feature, 0)
        out["threshold"][k, :m] = t.threshold
        value = t.value[:, 0, :]
        value = value / np.maximum(value.sum(axis=1, keepdims=True), 1e-12)
        out["value"][k, :m][:, classes] = value
    return out


def _probes(depth, rows, cols, band) -> tuple:
    """What Eq 1 reads for the pixels (rows, cols) of ``depth``: the depth
    image padded with a rim (flat) and its width and height, each pixel's
    row and column in it and its 1 / d(x). Outside ``band``
    (``demonstrator_band``'s mask and d0) and on the rim the depth is d0 +
    BEHIND_M, so a probe off the image lands on it."""
    mask, d0 = band
    far = d0 + BEHIND_M
    d = np.where(mask, depth, far).astype(np.float32)
    rim = np.pad(d, 1, constant_values=far).ravel()
    return (rim, d.shape[1] + 2, d.shape[0] + 2, rows + 1.0, cols + 1.0,
            (1.0 / d[rows, cols]).astype(np.float32))


@numba.njit(cache=True)
def _probe(rim, w, h, r0, c0, scale, col, row):
    r = min(max(np.rint(r0 + row * scale), 0.0), h - 1.0)
    c = min(max(np.rint(c0 + col * scale), 0.0), w - 1.0)
    return rim[int(r) * w + int(c)]


@numba.njit(cache=True)
def _eq1(rim, w, h, r0, c0, scale, pair):
    """Eq 1 of one pixel for one offset pair ((u_col, u_row), (v_col,
    v_row))."""
    return (_probe(rim, w, h, r0, c0, scale, pair[0, 0], pair[0, 1])
            - _probe(rim, w, h, r0, c0, scale, pair[1, 0], pair[1, 1]))


@numba.njit(cache=True)
def _all_features(rim, w, h, r0, c0, scale, offsets):
    out = np.empty((r0.size, offsets.shape[0]), np.float32)
    for i in range(r0.size):
        for f in range(offsets.shape[0]):
            out[i, f] = _eq1(rim, w, h, r0[i], c0[i], scale[i], offsets[f])
    return out


@numba.njit(cache=True)
def _forest_votes(rim, w, h, r0, c0, scale, offsets, left, right, feature,
                  threshold, value):
    """(pixels, classes) summed leaf distributions ``value`` of the trees
    (children ``left``/``right``, -1 at a leaf; split ``feature`` and
    ``threshold``) for the pixels whose Eq 1 reads ``_probes``: each pixel
    walks each tree, reading only the features on its path, and adds the
    leaves tree by tree, as scikit-learn's forest sums them."""
    votes = np.zeros((r0.size, value.shape[2]), np.float32)
    for i in range(r0.size):
        for k in range(left.shape[0]):
            node = 0
            while left[k, node] >= 0:
                x = _eq1(rim, w, h, r0[i], c0[i], scale[i],
                         offsets[feature[k, node]])
                node = left[k, node] if x <= threshold[k, node] \
                    else right[k, node]
            for c in range(value.shape[2]):
                votes[i, c] += value[k, node, c]
    return votes
