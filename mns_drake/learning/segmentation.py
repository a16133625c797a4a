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
  neighbours down without vetoing a movement that is only partly hidden.
  The decision on frame t is made once frame t + look_ahead is in: that
  is the look-ahead.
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

import dataclasses
import math

import numpy as np

IDLE, ACTIVE = 0, 1
# Still frames (zeta = 0) enter the geometric mean as this; infinite zeta
# (the first change of a stream) as ZETA_CAP (also the cap STSp reports).
ZETA_FLOOR, ZETA_CAP = 1e-6, 1e6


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
