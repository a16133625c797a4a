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
file holds no pickle; ``predict`` walks the trees in numpy, every pixel at
once. Pure numpy and scikit-learn.
"""

from __future__ import annotations

import copy

import numpy as np

# What a pixel is that is not one of the detector's parts: another part of
# the demonstrator (its legs, neck, shoulders) is class ``n_parts``; a
# pixel that is not the demonstrator's at all is OUTSIDE in a target map.
OUTSIDE = -1
# How much farther than the demonstrator's centre an off-band or
# off-image probe reads (m): relative, so that the features of a body do
# not change with its distance.
BEHIND_M = 1.0


# A channel's detector learns every FRAME_STRIDE-th frame by default, the
# frames its moving camera draws from the detector's sector
# (robot/cameras.py, MovingViewpoints).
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
                 pixels_per_frame: int = 200, max_samples: int = 60000,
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
        n, m = len(rows), len(offsets)
        read = self._feature_reader(depth, rows, cols, band, offsets)
        return read(np.repeat(np.arange(n), m),
                    np.tile(np.arange(m), n)).reshape(n, m)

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
        return rows, cols, _forest_votes(
            self.trees_, self._feature_reader(depth, rows, cols, band),
            rows.size)

    def _feature_reader(self, depth, rows, cols, band, offsets=None):
        """f(pixels, features) -> the feature ``features[i]`` (an index
        into ``offsets``, the learned pairs by default) of pixel
        ``pixels[i]`` of (rows, cols): Eq 1, computed only where asked
        (a tree's walk reads 16 of a pixel's 128). Outside ``band``
        (``demonstrator_band``'s mask and d0) a probe reads d0 +
        BEHIND_M."""
        offsets = self.offsets_ if offsets is None else offsets
        mask, d0 = band
        far = d0 + BEHIND_M
        d = np.where(mask, depth, far).astype(np.float32)
        # A rim of far depth: a probe off the image lands on it.
        rim = np.pad(d, 1, constant_values=far).ravel()
        h, w = d.shape[0] + 2, d.shape[1] + 2
        scale = 1.0 / d[rows, cols]
        r0, c0 = rows + 1.0, cols + 1.0

        def read(pixels, features):
            def probe(o):                # o: (m, 2) of (col, row)
                r = np.clip(np.rint(r0[pixels] + o[:, 1] * scale[pixels]),
                            0, h - 1)
                c = np.clip(np.rint(c0[pixels] + o[:, 0] * scale[pixels]),
                            0, w - 1)
                return rim[(r * w + c).astype(np.intp)]
            pairs = offsets[features]
            return (probe(pairs[:, 0]) - probe(pairs[:, 1])).astype(
                np.float32)
        return read

    def part_map(self, depth: np.ndarray) -> np.ndarray:
        """``predict`` as an image of depth's shape: the class of each grid
        pixel of the demonstrator, OUTSIDE elsewhere."""
        rows, cols, parts = self.predict(depth)
        out = np.full(np.shape(depth), OUTSIDE, np.int16)
        out[rows, cols] = parts
        return out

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


def _forest_votes(trees: dict, read, n_pixels: int) -> np.ndarray:
    """(pixels, classes) summed leaf distributions of ``trees`` for
    ``n_pixels`` pixels whose features ``read(pixels, features)`` gives:
    every (pixel, tree) descends one level at a time, all trees at once,
    and only those not yet at a leaf read a feature."""
    n_trees, n_nodes = trees["left"].shape
    first = (np.arange(n_trees) * n_nodes)[:, None]
    left = np.where(trees["left"] >= 0, trees["left"] + first, -1).ravel()
    right = (trees["right"] + first).ravel()
    feature = trees["feature"].ravel()
    threshold = trees["threshold"].ravel()
    # node[i, k]: where pixel i stands in tree k (flat over the trees).
    node = np.repeat(first.T, n_pixels, axis=0).ravel()
    pixel = np.repeat(np.arange(n_pixels), n_trees)
    walking = np.flatnonzero(left[node] >= 0)
    while walking.size:
        at = node[walking]
        go = read(pixel[walking], feature[at]) <= threshold[at]
        node[walking] = np.where(go, left[at], right[at])
        walking = walking[left[node[walking]] >= 0]
    value = trees["value"].reshape(n_trees * n_nodes, -1)
    node = node.reshape(n_pixels, n_trees)
    votes = np.zeros((n_pixels, value.shape[1]), np.float32)
    for k in range(n_trees):          # tree by tree, as fitted
        votes += value[node[:, k]]
    return votes
