"""Episodic segmentation (Eqs 12-13): primitives found online in a stream.

The change delta between consecutive frames (Eq 12, computed by the
feature model) is compared with the mean change so far: the significance
ratio zeta_t = (t - 1) delta_t / sum_{i<t} delta_i (Eq 13). The running sum
is kept exactly (one number); the paper's remark that the largest
eigenvalues of H approximate it is not needed.

The paper thresholds zeta itself (start when it rises above tau, end when
it falls below). On rendered frames zeta is jittery: the 40 x 30 grey
image changes only when an edge crosses enough of a pixel, so a slow arm
gives runs like 0.2, 0.02, 0.001, 0.1, and one threshold either cuts a
movement in two or joins a raise to the lower that follows it without a
pause. So the rule here, measured on the logged zeta of the default and
quick scenarios (three phases, every view; docs/scenario.md, "STSp"):

- zeta is smoothed over the ``2 look_ahead + 1`` frames centred on the
  frame decided, by a weighted geometric mean (triangular weights
  ``look_ahead + 1 - |k|``). Geometric, because zeta spans decades; a
  frame with no change at all (zeta = 0, a still robot) is floored at
  ``ZETA_FLOOR`` (a millionth of the mean change), so it pulls its
  neighbours down without vetoing a movement that is only partly hidden. The decision on
  frame t is made once frame t + look_ahead is in: that is the look-ahead.
- a primitive starts at the first frame whose smoothed zeta exceeds
  ``tau``, is confirmed once it exceeds ``tau_end`` (a start that falls
  back below ``tau`` unconfirmed was noise), and ends at the last frame
  above ``tau_end``. A higher end threshold because a PD-tracked arm
  settles on a long slow tail that the joint-speed truth (0.1 rad/s)
  already counts as still; a lower start threshold because the onset of a
  smooth movement is faint in the image.
- a primitive is split at a deep valley: a frame whose smoothed zeta is a
  local minimum below ``valley_ratio`` of the primitive's peak so far,
  exceeded ``valley_rise``-fold within the next ``valley_frames`` frames,
  ends one primitive (the frame before) and starts the next (the frame
  after). This is a raise turning into its lower without a pause where
  the turn stays visible: from behind (v4) the overhead arm keeps zeta
  at 2-4 % of its peak through the turn, above ``tau_end``; elsewhere a
  turn falls below ``tau_end`` anyway. The decision on frame t waits for
  frame t + look_ahead + valley_frames: that is the whole look-ahead
  (5 frames, 0.17 s at 30 fps, by default).
- runs shorter than ``min_frames`` are dropped.

A noisy stream never stops changing: salt-and-pepper noise that the
median filter leaves moves the slow features a little at every frame, so
zeta of a still robot stays near 1, far above ``tau_end``, and nothing
ever ends (docs/scenario.md, "Noise"). So the change has the stream's own
noise floor taken off before zeta is formed: the floor is the least mean
change over ``2 look_ahead + 1`` frames within the last
``noise_floor_frames`` frames (minimum statistics: some stretch of a
stream of primitives is still, and there only the noise changes), and
delta - ``noise_floor_factor`` x floor (at least 0) is what Eq 13 divides.
On a clean rendered stream a still frame does not change at all, the
floor is 0 and the rule is the one above.
"""

from __future__ import annotations

import copy
import dataclasses
import math

import numpy as np

IDLE, ACTIVE = 0, 1
# Still frames (zeta = 0) enter the geometric mean as this; infinite zeta
# (the first change of a stream) as ZETA_CAP (also the cap STSp reports).
ZETA_FLOOR, ZETA_CAP = 1e-6, 1e6


def _shallow_copy(obj):
    """A copy sharing every attribute (``copy.copy`` without its
    protocol's cost)."""
    other = obj.__class__.__new__(obj.__class__)
    other.__dict__.update(obj.__dict__)
    return other


@dataclasses.dataclass
class EpisodicSegmenter:
    """Online start/end detection from a stream of changes delta_t.

    Parameters
    ----------
    tau : start threshold on the smoothed significance ratio (the paper's
        single threshold: 0.0125).
    tau_end : confirmation and end threshold (>= tau).
    look_ahead : the smoothing half-width (0 thresholds zeta itself, as
        the paper).
    valley_ratio, valley_rise, valley_frames : the valley split (see the
        module docstring; valley_frames 0 turns it off).
    min_frames : shortest primitive kept.
    noise_floor_factor : how many noise floors are taken off each change
        (0: none, the paper's rule).
    noise_floor_frames : the frames the floor is the least of.

    Attributes
    ----------
    n_frames_ : frames seen. sum_delta_ : sum of their changes.
    state_ : IDLE or ACTIVE (as of the last frame decided).
    smoothed_ : smoothed zeta of the newest frame smoothed (0 before any);
        it is decided valley_frames frames later.
    segments_ : (start, end) frames, inclusive.
    """
    tau: float = 2e-3
    tau_end: float = 6e-3
    look_ahead: int = 2
    valley_ratio: float = 0.05
    valley_rise: float = 8.0
    valley_frames: int = 3
    min_frames: int = 6
    noise_floor_factor: float = 0.0
    noise_floor_frames: int = 90
    n_frames_: int = 0
    sum_delta_: float = 0.0
    state_: int = IDLE
    smoothed_: float = 0.0
    segments_: list = dataclasses.field(default_factory=list)
    # Frames are numbered from the stream's start (``restart``).
    origin_: int = 0
    # log zeta of the last 2 look_ahead + 1 frames (None: a skipped frame).
    _window: list = dataclasses.field(default_factory=list)
    # (frame, smoothed zeta) smoothed but not yet decided, oldest first.
    _queue: list = dataclasses.field(default_factory=list)
    _previous: float = 0.0          # smoothed zeta of the last frame decided
    _peak: float = 0.0              # of the open primitive so far
    _confirmed: bool = False
    _start: int = -1
    _last_above: int = -1
    # The last 2 look_ahead + 1 changes, and their means over the last
    # noise_floor_frames frames (the floor is the least).
    _recent: list = dataclasses.field(default_factory=list)
    _levels: list = dataclasses.field(default_factory=list)

    def __post_init__(self):
        if not 0 < self.tau <= self.tau_end:
            raise ValueError(f"need 0 < tau <= tau_end, not tau={self.tau},"
                             f" tau_end={self.tau_end}")
        if self.look_ahead < 0 or self.min_frames < 1:
            raise ValueError("look_ahead must be >= 0 and min_frames >= 1")
        if not (0 < self.valley_ratio < 1 and self.valley_rise > 1
                and self.valley_frames >= 0):
            raise ValueError("need 0 < valley_ratio < 1, valley_rise > 1 and"
                             " valley_frames >= 0")
        if self.noise_floor_factor < 0 or self.noise_floor_frames < 1:
            raise ValueError("need noise_floor_factor >= 0 and "
                             "noise_floor_frames >= 1")

    def significance(self, delta: float) -> float:
        """zeta of Eq 13 for the next frame's change (inf if nothing has
        changed before and this does)."""
        if self.sum_delta_ > 0:
            return self.n_frames_ * delta / self.sum_delta_
        return 0.0 if delta == 0 else np.inf

    def update(self, delta: float) -> float:
        """Takes the next frame's change; returns its zeta."""
        # Scalars: math, not numpy (this runs for every frame of every
        # view, twice).
        if not math.isfinite(delta) or delta < 0:
            raise ValueError(f"delta must be finite and >= 0, not {delta}")
        if self.noise_floor_factor > 0:
            delta = max(0.0, delta - self.noise_floor_factor
                        * self._noise_floor(delta))
        zeta = self.significance(delta)
        self.n_frames_ += 1
        self.sum_delta_ += delta
        self._push(math.log(min(max(zeta, ZETA_FLOOR), ZETA_CAP)))
        return zeta

    def _noise_floor(self, delta: float) -> float:
        # Reassigned, never mutated: copies of the segmenter share them.
        # A level is a whole window's mean: a stream's first change (0,
        # nothing before it) is no floor.
        n = 2 * self.look_ahead + 1
        self._recent = (self._recent + [delta])[-n:]
        if len(self._recent) == n:
            self._levels = (self._levels + [sum(self._recent) / n])[
                -self.noise_floor_frames:]
        return min(self._levels) if self._levels else 0.0

    def skip(self) -> None:
        """Counts a frame that could not be used: time moves on, the
        running mean stays as it was and the frame drops out of the
        smoothing."""
        self.n_frames_ += 1
        self.sum_delta_ += self.sum_delta_ / max(self.n_frames_ - 1, 1)
        self._push(None)

    def _push(self, log_zeta) -> None:
        h = self.look_ahead
        self._window = (self._window + [log_zeta])[-(2 * h + 1):]
        t = self.n_frames_ - 1 - self.origin_ - h      # the frame decided
        if t < 0:
            return
        # The window ends at frame t + h; at a stream's start it holds
        # fewer than h frames before t.
        weights = [h + 1 - abs(k) for k in range(-h, h + 1)][
            -len(self._window):]
        pairs = [(w, v) for w, v in zip(weights, self._window)
                 if v is not None]
        if not pairs or self._window[-h - 1] is None:
            return                     # frame t itself was skipped
        total = sum(w for w, _ in pairs)
        self.smoothed_ = math.exp(sum(w * v for w, v in pairs) / total)
        # Reassigned, never mutated: copies of the segmenter share it.
        self._queue = self._queue + [(t, self.smoothed_)]
        if len(self._queue) > self.valley_frames:
            (t, s), *self._queue = self._queue
            self._decide(t, s, [v for _, v in self._queue])

    def _decide(self, t: int, s: float, ahead: list) -> None:
        previous, self._previous = self._previous, s
        if self.state_ == IDLE:
            if s > self.tau:
                self.state_, self._start, self._last_above = ACTIVE, t, t
                self._confirmed = s > self.tau_end
                self._peak = s
        elif not self._confirmed:
            self._peak = max(self._peak, s)
            if s > self.tau:
                self._last_above = t
                self._confirmed = s > self.tau_end
            else:
                self.state_ = IDLE
        elif s > self.tau_end:
            if self._is_valley(t, s, previous, ahead):
                self._close(t - 1)
                self.state_, self._start, self._last_above = ACTIVE, t + 1, \
                    t + 1
                self._peak = 0.0
                return
            self._last_above = t
            self._peak = max(self._peak, s)
        else:
            self._close(self._last_above)
            self.state_ = IDLE

    def _is_valley(self, t, s, previous, ahead) -> bool:
        return (self.valley_frames > 0 and len(ahead) == self.valley_frames
                and s < self.valley_ratio * self._peak
                and t - self._start >= self.min_frames
                and s < previous and ahead[0] >= s
                and max(ahead) > self.valley_rise * s)

    def _close(self, end: int) -> None:
        if end - self._start + 1 >= self.min_frames:
            # Reassigned, never mutated: copies of the segmenter share it.
            self.segments_ = self.segments_ + [(self._start, end)]

    def restart(self) -> None:
        """Starts a new stream (a new phase): frames are numbered from 0
        again and no primitive is open; the mean change learned so far is
        kept, so zeta keeps its scale."""
        self.origin_ = self.n_frames_
        self.segments_ = []
        self._window, self._queue = [], []
        self._recent, self._levels = [], []
        self.state_, self._confirmed, self.smoothed_ = IDLE, False, 0.0
        self._previous = self._peak = 0.0
        self._start = self._last_above = -1

    @property
    def segment_index(self) -> int:
        """Primitives completed so far (the current one's index if active)."""
        return len(self.segments_)


def segment_stream(deltas, **kwargs) -> tuple[np.ndarray, list]:
    """Runs a fresh segmenter over ``deltas``; returns (zeta, segments)."""
    segmenter = EpisodicSegmenter(**kwargs)
    zeta = np.array([segmenter.update(float(d)) for d in deltas])
    return zeta, list(segmenter.segments_)


def raw_frame_changes(frames: np.ndarray) -> np.ndarray:
    """The baseline's delta: squared raw difference of consecutive frames
    (rows), zero for the first."""
    frames = np.asarray(frames, float)
    d = np.zeros(len(frames))
    d[1:] = np.sum(np.diff(frames, axis=0) ** 2, axis=1)
    return d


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
    segments and gives ``features_``. (Learned from the moving camera's
    frames alone, the segmentation of the profile views lost boundaries:
    quick scenario, F1 0.76 from 0.96.) The second model learns in the
    same blocks but does not learn a novel frame at once: nothing
    segments on it, and its dictionary is the same either way.

    With ``change_half_width`` h > 0, the change of frame t is that of
    its slow features from frame t - h to frame t + h, per frame:
    delta_t = |y_{t+h} - y_{t-h}|^2 / (2h)^2 (Eq 12 over 2h frames).
    Noise that is new at every frame adds to it 1 / (2h)^2 of what it adds
    to consecutive frames' change, a movement as much; the decision on
    frame t waits h frames longer. A denoised noisy stream uses it (h = 4
    cuts the change noise 64-fold; docs/scenario.md, "Noise").

    Parameters
    ----------
    model : an estimator of ``mns_drake.learning.inc_ksfa``.
    tolerant_model : optional second estimator (see above).
    change_half_width : h above (0: consecutive frames, Eq 12 as printed).
    segmenter_params : keyword arguments of ``EpisodicSegmenter``.

    Copies share the model until one of them learns (copy on write): the
    systems framework copies a LeafSystem's state at every event, and the
    model changes only once a block.
    """

    def __deepcopy__(self, memo):
        # The segmenters' lists are reassigned, never mutated, so a shallow
        # copy of each is a snapshot (the framework copies this state twice
        # a frame: with copy.copy this took 26 us, now under 3).
        other = _shallow_copy(self)
        other.segmenter_ = _shallow_copy(self.segmenter_)
        other.baseline_ = _shallow_copy(self.baseline_)
        other.pending_ = list(self.pending_)
        other._model_shared = other._tolerant_shared = True
        self._model_shared = self._tolerant_shared = True
        return other

    def __init__(self, model, *, warm_up_frames=150, block_frames=10,
                 tolerant_model=None, change_half_width=0,
                 **segmenter_params):
        self.model = model
        self.change_half_width = change_half_width
        # The slow features of the last 2 h + 1 frames (None: rejected).
        self.recent_features_ = []
        # The view-tolerant features' estimator (see the class), its block
        # under way and its latest features.
        self.tolerant_model = tolerant_model
        self.tolerant_pending_ = []
        self.tolerant_features_ = None
        # STSp's framing (``mns_drake.framing``): the demonstrator at rest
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
                    ) -> "SlowFeatureSegmenter":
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

    def step(self, x: np.ndarray, learn_from: np.ndarray | None = None
             ) -> None:
        """Learns and segments the next frame; the tolerant model, if any,
        learns ``learn_from`` (default ``x``)."""
        x = np.asarray(x, dtype=float).ravel()
        y = x if learn_from is None else np.asarray(
            learn_from, dtype=float).ravel()
        if not (np.all(np.isfinite(x)) and np.all(np.isfinite(y))):
            raise ValueError("frame holds NaN or infinite values")
        if y.shape != x.shape:
            raise ValueError(f"learn_from has {y.size} values, the frame "
                             f"{x.size}")
        if learn_from is not None and self.tolerant_model is None:
            raise ValueError("learn_from needs a tolerant_model")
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
        if self.tolerant_model is not None and self.learning:
            self._learn_tolerant(y, block)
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
        if self.tolerant_model is not None:
            t = self.tolerant_model
            self.tolerant_features_ = (t.expand(x[None])[0] - t.mean_) @ t.W_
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
        dy = (z - z_prev) @ self.model.W_
        return float(dy @ dy)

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
        dy = last - first
        self.zeta_ = self.segmenter_.update(float(dy @ dy) / (2 * h) ** 2)

    def _learn_tolerant(self, y, block: int) -> None:
        # Blocks only: a novel frame waits for its block. Its dictionary is
        # the same either way (partial_fit tests a block's frames one by
        # one against the dictionary as it grows), the block's frames are
        # expanded on the grown dictionary (no zero padding), and nothing
        # segments on these features. Learned at once, each novel frame of
        # a moving camera cost an eigen-update at up to 500 atoms: a third
        # of a babbling shard's time. The block list is reassigned, never
        # appended to, so copies share it safely.
        pending = self.tolerant_pending_ + [y]
        if len(pending) >= block:
            if getattr(self, "_tolerant_shared", False):
                self.tolerant_model = copy.copy(self.tolerant_model)
                self._tolerant_shared = False
            self.tolerant_model.partial_fit(np.array(pending))
            pending = []
        self.tolerant_pending_ = pending
