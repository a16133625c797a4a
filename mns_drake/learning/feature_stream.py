"""STSp's stream: a frame's slow features learned online (Eqs 7-11), its
change (Eq 12) segmented by the episodic segmenter (Eq 13,
``mns_drake/learning/segmentation.py``)."""

from __future__ import annotations

import copy

import numpy as np

from mns_drake.learning.segmentation import EpisodicSegmenter
from mns_drake.perception.body_parts import centroids_of


def _shallow_copy(obj):
    """A copy sharing every attribute (``copy.copy`` without its
    protocol's cost)."""
    other = obj.__class__.__new__(obj.__class__)
    other.__dict__.update(obj.__dict__)
    return other


class SlowFeatureSegmenter:
    """STSp's stream: slow features learned online, segmented by Eqs 12-13.

    Each frame x_t (a preprocessed image as a vector) is first learned, so
    that a pose never seen before already has features, then measured:
    delta_t = |W^T (z_t - z_{t-1})|^2 (Eq 12) feeds the segmenter. The model
    is updated frame by frame for the first ``warm_up_frames`` frames, then
    in blocks of ``block_frames`` (a block update is cheaper, and once the
    features have settled a few frames of lag cost nothing), except that a
    novel frame (one that joins the kernel dictionary) is learned at once:
    a model that has not learned a pose yet is blind to movement there.
    Beside it runs the plain baseline: the same rule on raw frame
    differences.

    With a ``tolerant_model`` (STSp's viewpoint variety), a second
    estimator learns frames of a camera moving about this one's pose
    (``step``'s ``learn_from``): its slow features of each frame,
    ``tolerant_features_``, ignore small changes of viewpoint. The first
    model, learned from the view's own frames as without it, is what
    segments and gives ``features_``: learned from the moving camera's
    frames alone, the profile views' segmentation loses boundaries
    (docs/view_invariance.md, "2. Viewpoint variety"). The second model
    learns in the same blocks but does not learn a novel frame at once:
    nothing
    segments on it, and its dictionary is the same either way. With
    ``tolerant_block_frames`` it learns in blocks of that many frames
    from the first frame on instead (nothing reads these features before
    the phase that learns them ends, and each block costs an
    eigen-update at up to 500 atoms); ``end_of_phase`` learns the last,
    partial block, so that every frame is learned.

    With ``segmentation_components`` l > 0, the change is measured on the
    l slowest features only (the l of Eq 12), while ``features_`` keeps
    all of the model's: the slowest l of a model of more features are the
    features of a model of l (Eqs 6-8 keep the eigenvectors of least
    eigenvalue, the rest of the model is learned alike), so the channel
    segments as one of l features does and PF and STSa memorize more.

    With ``change_half_width`` h > 0, the change of frame t is that of
    its slow features from frame t - h to frame t + h, per frame:
    delta_t = |y_{t+h} - y_{t-h}|^2 / (2h)^2 (Eq 12 over 2h frames).
    Noise that is new at every frame adds to it 1 / (2h)^2 of what it adds
    to consecutive frames' change, a movement as much; the decision on
    frame t waits h frames longer. A denoised noisy stream uses it (h = 4
    cuts the change noise 64-fold; docs/scenario.md, "Noise").

    With a ``part_detector`` (``BodyPartDetector``; view-tolerant features
    on body parts), the channel also learns to find the demonstrator's
    body parts in its depth images while it learns (``learn_parts``, from
    its own body: the moving camera's view of the mirror twin and that
    camera's label image), fitted by ``end_of_phase``; a later phase reads
    body parts through it (``detect_parts``) instead of a label image.

    Parameters
    ----------
    model : an estimator of ``mns_drake.learning.inc_ksfa``.
    tolerant_model : optional second estimator (see above).
    tolerant_block_frames : the tolerant model's block (None: the first
        model's warm-up and blocks).
    tolerant_input : the name of what the tolerant model reads (the
        caller's: STSp's ``viewpoint_variety.tolerant_input``).
    change_half_width : h above (0: consecutive frames, Eq 12 as printed).
    segmentation_components : l above (0: every feature).
    part_detector : optional ``BodyPartDetector`` (see above).
    segmenter_params : keyword arguments of ``EpisodicSegmenter``.

    Copies share the model until one of them learns (copy on write): the
    systems framework copies a LeafSystem's state at every event, and the
    model changes only once a block.
    """

    def __deepcopy__(self, memo):
        # The segmenters' lists are reassigned, never mutated, so a shallow
        # copy of each is a snapshot (the framework copies this state twice
        # a frame, and copy.copy's protocol is slow).
        other = _shallow_copy(self)
        other.segmenter_ = _shallow_copy(self.segmenter_)
        other.baseline_ = _shallow_copy(self.baseline_)
        other.pending_ = list(self.pending_)
        other._model_shared = other._tolerant_shared = True
        self._model_shared = self._tolerant_shared = True
        return other

    def __init__(self, model, *, warm_up_frames=150, block_frames=10,
                 tolerant_model=None, tolerant_block_frames=None,
                 tolerant_input="image", change_half_width=0,
                 segmentation_components=0, part_detector=None,
                 **segmenter_params):
        self.model = model
        self.part_detector = part_detector
        self.change_half_width = change_half_width
        self.segmentation_components = segmentation_components
        # The slow features of the last 2 h + 1 frames (None: rejected).
        self.recent_features_ = []
        # The view-tolerant features' estimator (see the class), its block
        # under way and its latest features.
        self.tolerant_model = tolerant_model
        self.tolerant_block_frames = tolerant_block_frames
        self.tolerant_input = tolerant_input
        self.tolerant_pending_ = []
        self.tolerant_features_ = None
        # STSp's framing (``perception.framing``): the demonstrator at rest
        # as this channel's camera framed it while it learned, as the
        # current phase's camera frames it, and the warp between the two
        # (False: none needed).
        self.framing_reference_ = None
        self.framing_seen_ = None
        self.framing_warp_ = None
        self.warm_up_frames = warm_up_frames
        self.block_frames = block_frames
        self.segmenter_ = EpisodicSegmenter(**segmenter_params)
        self.baseline_ = EpisodicSegmenter(**segmenter_params)
        self.n_frames_ = 0
        self.last_frame_ = None
        self.pending_ = []
        self.features_ = None
        self.zeta_ = 0.0
        self.rejected_frames_ = 0
        self._last_z = None
        # Off: the features are frozen (later phases recall with what
        # babbling learned); segmentation goes on.
        self.learning = True

    def frozen_copy(self, *, change_half_width: int | None = None,
                    noise_floor_factor: float | None = None
                    ) -> SlowFeatureSegmenter:
        """A copy for a later phase: features frozen (nothing learned),
        a new stream whose frames count from 0, the mean change kept;
        segmented with ``change_half_width`` and ``noise_floor_factor``
        when given (a denoised noisy stream's)."""
        other = copy.deepcopy(self)
        if change_half_width is not None:
            other.change_half_width = change_half_width
        if noise_floor_factor is not None:
            for segmenter in (other.segmenter_, other.baseline_):
                segmenter.noise_floor_factor = noise_floor_factor
        other.learning = False
        other.pending_ = []
        for segmenter in (other.segmenter_, other.baseline_):
            segmenter.restart()
        other.last_frame_ = other._last_z = other.features_ = None
        other.zeta_ = 0.0
        other.rejected_frames_ = 0
        other.recent_features_ = []
        other.framing_seen_ = other.framing_warp_ = None
        other.tolerant_pending_ = []
        return other

    def end_of_phase(self) -> SlowFeatureSegmenter:
        """This channel with its tolerant model's last, partial block
        learned (a copy; this one is left as it is), or itself when
        nothing is pending."""
        # Only a learning channel has frames pending (frozen_copy drops
        # them, and a frozen channel adds none).
        detector = self.part_detector
        unfitted = detector is not None and bool(detector.samples_)
        if not self.tolerant_pending_ and not unfitted:
            return self
        other = copy.deepcopy(self)
        if self.tolerant_pending_:
            other._fit_tolerant(other.tolerant_pending_)
            other.tolerant_pending_ = []
        if unfitted:
            other.part_detector = copy.copy(detector).fit()
        return other

    def parts_due(self) -> bool:
        """Whether the part detector learns from this frame: every
        ``frame_stride``-th frame of a learning channel with one."""
        detector = self.part_detector
        return detector is not None and self.learning and \
            self.n_frames_ % detector.frame_stride == 0

    def learn_parts(self, depth: np.ndarray, targets: np.ndarray) -> None:
        """Gives the part detector one frame of its own body to learn
        from (``BodyPartDetector.partial_fit``)."""
        # Copy on write: copies of this channel share the detector.
        self.part_detector = copy.copy(self.part_detector).partial_fit(
            depth, targets)

    def detect_parts(self, depth: np.ndarray) -> np.ndarray:
        """The part detector's part map of a depth image
        (``BodyPartDetector.part_map``)."""
        return self.part_detector.part_map(depth)

    def part_centroids(self, depth: np.ndarray) -> np.ndarray | None:
        """``body_parts.part_centroids`` of the parts the part detector
        finds in a depth image (None: torso or head not found)."""
        rows, cols, parts = self.part_detector.predict(depth)
        return centroids_of(rows, cols, parts,
                            self.part_detector.min_part_pixels)

    def reject(self) -> None:
        """Skips a frame that failed its checks: nothing is learned, the
        segmenters only count it (so frame numbers stay those of time)."""
        self.rejected_frames_ += 1
        if self.change_half_width:
            self._push_change(None)
        else:
            self.segmenter_.skip()
        self.baseline_.skip()
        self.n_frames_ += 1

    def step(self, x: np.ndarray, learn_from: np.ndarray | None = None,
             tolerant_x: np.ndarray | None = None,
             tolerant_seen: bool = True) -> None:
        """Learns and segments the next frame. The tolerant model, if any,
        reads ``tolerant_x`` (default ``x``: another input, such as the
        body parts of ``perception.body_parts``, may stand in) and learns
        ``learn_from`` (default what it reads); with ``tolerant_seen``
        False it neither reads nor learns this frame (its input could not
        be had) and its features hold."""
        x = np.asarray(x, dtype=float).ravel()
        t_in = x if tolerant_x is None else np.asarray(
            tolerant_x, dtype=float).ravel()
        y = t_in if learn_from is None else np.asarray(
            learn_from, dtype=float).ravel()
        if not (np.all(np.isfinite(x)) and np.all(np.isfinite(y))
                and np.all(np.isfinite(t_in))):
            raise ValueError("frame holds NaN or infinite values")
        if y.shape != t_in.shape:
            raise ValueError(f"learn_from has {y.size} values, the "
                             f"tolerant model's input {t_in.size}")
        if (learn_from is not None or tolerant_x is not None) \
                and self.tolerant_model is None:
            raise ValueError("learn_from or tolerant_x needs a "
                             "tolerant_model")
        novel = self.learning and self.model.is_novel(x)
        if self.learning:
            self.pending_.append(x)
        block = 1 if self.n_frames_ < self.warm_up_frames else \
            self.block_frames
        if self.pending_ and (len(self.pending_) >= block or novel):
            if getattr(self, "_model_shared", False):
                # Shallow: learning rebinds the model's arrays, never
                # writes into them, so the 2 MB model need not be copied
                # at every update.
                self.model = copy.copy(self.model)
                self._model_shared = False
            self.model.partial_fit(np.array(self.pending_))
            self.pending_ = []
        if self.tolerant_model is not None and self.learning \
                and tolerant_seen:
            self._learn_tolerant(y, block if self.tolerant_block_frames
                                 is None else self.tolerant_block_frames)
        # Each frame is expanded once; the previous frame's expansion is
        # reused unless the expansion has grown since.
        z = self.model.expand(x[None])[0]
        self.baseline_.update(0.0 if self.last_frame_ is None else float(
            np.sum((x - self.last_frame_) ** 2)))
        self.features_ = (z - self.model.mean_) @ self.model.W_
        if self.change_half_width:
            self._push_change(self.features_)
        else:
            self.zeta_ = self.segmenter_.update(self._change(z))
        t = self.tolerant_model
        # None before the tolerant model's first block is learned.
        if t is not None and hasattr(t, "W_") and tolerant_seen:
            self.tolerant_features_ = \
                (t.expand(t_in[None])[0] - t.mean_) @ t.W_
        self.last_frame_, self._last_z = x, z
        self.n_frames_ += 1

    def _change(self, z) -> float:
        """Eq 12 between the previous frame and this one (expanded as z),
        under the current model (0 for a stream's first frame)."""
        if self.last_frame_ is None:
            return 0.0
        z_prev = self._last_z
        if z_prev is None or len(z_prev) != len(z):
            z_prev = self.model.expand(self.last_frame_[None])[0]
        dy = (z - z_prev) @ self._change_weights()
        return float(dy @ dy)

    def _change_weights(self) -> np.ndarray:
        """The columns of W that Eq 12 measures the change on."""
        W = self.model.W_
        return W[:, :self.segmentation_components] \
            if self.segmentation_components else W

    def _push_change(self, features) -> None:
        """Adds frame t + h's features; segments frame t with the change
        from t - h to t + h."""
        h = self.change_half_width
        # Reassigned, never mutated: copies of the channel share it.
        self.recent_features_ = (self.recent_features_
                                 + [features])[-(2 * h + 1):]
        if len(self.recent_features_) <= h:
            return                  # frame t - h does not exist yet
        first, last = self.recent_features_[0], self.recent_features_[-1]
        if len(self.recent_features_) < 2 * h + 1 or first is None or \
                last is None or first.shape != last.shape:
            # A stream's first h frames have no frame t - h; a rejected
            # frame, or features that grew in between, no change.
            self.segmenter_.skip()
            return
        dy = (last - first)[:self.segmentation_components or None]
        self.zeta_ = self.segmenter_.update(float(dy @ dy) / (2 * h) ** 2)

    def _learn_tolerant(self, y, block: int) -> None:
        # Blocks only: a novel frame waits for its block. Its dictionary is
        # the same either way (partial_fit tests a block's frames one by
        # one against the dictionary as it grows), the block's frames are
        # expanded on the grown dictionary (no zero padding), and nothing
        # segments on these features. Learned at once, each novel frame of
        # a moving camera would cost an eigen-update at up to 500 atoms
        # (docs/performance.md). The block list is reassigned, never
        # appended to, so copies share it safely.
        pending = self.tolerant_pending_ + [y]
        if len(pending) >= block:
            self._fit_tolerant(pending)
            pending = []
        self.tolerant_pending_ = pending

    def _fit_tolerant(self, frames) -> None:
        # Copy on write: a copy of this channel may share the model.
        if getattr(self, "_tolerant_shared", False):
            self.tolerant_model = copy.copy(self.tolerant_model)
            self._tolerant_shared = False
        self.tolerant_model.partial_fit(np.array(frames))
