"""STSp, the posterior superior temporal sulcus: view-dependent vision.

One STSp channel per camera view, each with its own model (STSp is
view-dependent). At every camera frame it preprocesses the image (grey,
optional switching median filter, area downsampling, scaling to [0, 1]),
learns its slow features online (Inc-KSFA, Eqs 7-11, or an ablation's
block) and segments the stream into primitives (Eqs 12-13). The learned
model lives in the context (abstract state), never on ``self``.

Ports
-----
input ``rgba_image`` (and ``learning_image``, a moving camera's, for a
channel with view-tolerant features; with view-tolerant features on body
parts, ``label_image`` and, while they learn, ``learning_label_image``:
``perception.body_parts``; a channel that learns its own part detector
also reads ``learning_depth_image`` while it learns, and only
``depth_image`` in later phases: ``learning/body_part_detector.py``);
outputs ``slow_features``
(n_components; with view-tolerant features also
``tolerant_slow_features``, of the tolerant model's n_components),
``significance_ratio`` (zeta of Eq 13), ``smoothed_significance_ratio``
(what segmentation thresholds: zeta smoothed, of the frame ``look_ahead``
frames back), ``segment_state`` (0 idle, 1 active, as of the frame
``look_ahead + valley_frames`` back: the last one decided),
``segment_index`` (primitives completed) and ``last_segment``
([primitives completed, first frame, last frame] of the latest one, frames
counted from 0 at t = 0; -1 before any).

A frame that is empty, of the wrong size or blank (all one colour at
STSp's resolution) is skipped and counted (``rejected_frames_`` of the
channel), never learned.
"""

from __future__ import annotations

import copy
import dataclasses

import cv2
import numpy as np
from pydrake.common.value import Value
from pydrake.systems.framework import LeafSystem
from pydrake.systems.sensors import ImageDepth32F, ImageLabel16I, ImageRgba8U

from mns_drake.areas.events import Segment, pack
from mns_drake.learning.body_part_detector import OUTSIDE, BodyPartDetector
from mns_drake.learning.feature_stream import SlowFeatureSegmenter
from mns_drake.learning.inc_ksfa import (
    IncrementalKernelSFA,
    IncrementalLinearSFA,
    IncrementalPCA,
)
from mns_drake.learning.segmentation import ZETA_CAP
from mns_drake.perception.body_parts import (
    PARTS,
    body_part_vector,
    centred_vector,
)
from mns_drake.perception.body_parts import SIZE as BODY_PART_VALUES
from mns_drake.perception.framing import (
    apply_warp,
    frame_warp,
    measure_framing,
)
from mns_drake.plugins.registry import check_feature_block, make_feature_block
from mns_drake.scenario.areas import IncKsfa, LinearSfa, Pca, Plugin

# Neighbours of its own value an impulse may have (see impulses), and the
# largest window the switching median grows to.
_IMPULSE_NEIGHBOURS = 5
_LARGEST_WINDOW = 15
# What an impulse is in the switching median's windows (above any grey).
_NO_VOTE = np.iinfo(np.uint16).max
# Odd-even transposition sort of 9 values: 9 rounds of neighbours'
# compare-exchanges (36 of them; sorted by the 0-1 principle).
_NETWORK_3X3 = [(i, i + 1) for r in range(9) for i in range(r % 2, 8, 2)]

# A 320 x 240 frame is too small to split across threads: OpenCV's pool
# only waits on cores the renderer keeps busy.
cv2.setNumThreads(1)


def make_feature_model(config, features=None, n_components=None,
                       n_inputs=None):
    """The feature block of an ``STSp`` scenario record (``features``: its
    ``features`` block, or another in its place; ``n_components``: slow
    features, None the record's; ``n_inputs``: the values of its input,
    None STSp's frame)."""
    f = config.features if features is None else features
    n = config.n_components if n_components is None else n_components
    if isinstance(f, Plugin):
        # A block from outside: held to its contract on a copy first.
        def make():
            return make_feature_block(f.name, f.settings, n_components=n,
                                      whiten_tol=config.whiten_tol)
        check_feature_block(f.name, make(), n_inputs or
                            config.image_width * config.image_height)
        return make()
    if isinstance(f, IncKsfa):
        return IncrementalKernelSFA(
            n_components=n, gamma=f.gamma,
            max_dictionary=f.max_dictionary, ald_threshold=f.ald_threshold,
            whiten_tol=config.whiten_tol)
    cls = {LinearSfa: IncrementalLinearSFA, Pca: IncrementalPCA}[type(f)]
    return cls(n_components=n, whiten_tol=config.whiten_tol,
               max_rank=f.max_rank)


def make_channel(config, tolerant_dictionary: int | None = None,
                 tolerant_block_frames: int | None = None,
                 tolerant_components: int | None = None,
                 tolerant_gamma: float | None = None,
                 tolerant_input: str = "image"
                 ) -> SlowFeatureSegmenter:
    """A new channel; with ``tolerant_dictionary``, also view-tolerant
    features (learned from a moving camera: ``SlowFeatureSegmenter``), of
    that kernel dictionary budget and ``tolerant_gamma`` (None: the
    channel's) when the features are Inc-KSFA, learned in blocks of
    ``tolerant_block_frames`` (None: the channel's own),
    ``tolerant_components`` of them (None: as many as the channel's
    own), reading ``tolerant_input`` ("image" or "body_parts")."""
    tolerant = None
    if tolerant_dictionary is not None:
        f = config.features
        if isinstance(f, IncKsfa):
            f = dataclasses.replace(f, max_dictionary=tolerant_dictionary,
                                    gamma=tolerant_gamma or f.gamma)
        tolerant = make_feature_model(
            config, f, tolerant_components,
            BODY_PART_VALUES if tolerant_input == "body_parts" else None)
    return SlowFeatureSegmenter(
        make_feature_model(config), tolerant_model=tolerant,
        tolerant_block_frames=tolerant_block_frames,
        tolerant_input=tolerant_input,
        warm_up_frames=config.warm_up_frames,
        block_frames=config.block_frames, tau=config.tau,
        tau_end=config.tau_end, look_ahead=config.look_ahead,
        valley_ratio=config.valley_ratio, valley_rise=config.valley_rise,
        valley_frames=config.valley_frames, min_frames=config.min_frames,
        noise_floor_factor=config.noise_floor_factor,
        noise_floor_frames=config.noise_floor_frames,
        change_half_width=config.change_half_width,
        segmentation_components=config.segmentation_components)


def make_varied_channel(config, variety, seed=0) -> SlowFeatureSegmenter:
    """A new channel of a view with a moving camera while babbling: its
    view-tolerant features as the scenario's ``viewpoint_variety`` record
    sets them, and on body parts read by a detector of its own
    (``body_parts_from: detector``) a new ``BodyPartDetector`` seeded by
    ``seed`` (a ``seeds.stream``)."""
    on_parts = variety.tolerant_input == "body_parts"
    channel = make_channel(
        config, tolerant_dictionary=variety.max_dictionary,
        tolerant_block_frames=variety.block_frames,
        tolerant_components=variety.components(config),
        tolerant_gamma=variety.body_parts_gamma if on_parts else None,
        tolerant_input=variety.tolerant_input)
    if variety.learns_detector():
        channel.part_detector = BodyPartDetector(
            n_parts=len(PARTS), stride=variety.detector_pixel_stride,
            frame_stride=variety.detector_frame_stride, random_state=seed)
    return channel


def part_targets(body_part_labels, body_labels) -> np.ndarray:
    """Label value (16 bits) -> the part detector's training target: the
    index in PARTS of each value of ``body_part_labels``, len(PARTS) for
    the demonstrator's other bodies (``body_labels``), OUTSIDE for the
    rest (another robot, the background)."""
    table = np.full(1 << 16, OUTSIDE, np.int8)
    table[np.asarray(body_labels, np.int64) & 0xFFFF] = len(PARTS)
    table[np.asarray(body_part_labels, np.int64) & 0xFFFF] = np.arange(
        len(PARTS))
    return table


def stsp_input(rgba: np.ndarray, config, size, channel=None) -> tuple:
    """(x, None): the STSp input vector of a camera frame (``preprocess``),
    or (None, why) when the frame cannot be used: empty, of the wrong size
    (rows, columns), or blank at STSp's resolution (its input is constant:
    a dead camera, all one colour).

    With ``config.framing == "body"``, ``channel``'s framing is applied
    (``frame_channel``)."""
    if rgba.size == 0:
        return None, "empty"
    if rgba.shape[:2] != tuple(size) or rgba.ndim != 3:
        return None, f"size {rgba.shape[:2]} is not {tuple(size)}"
    grey = grey_frame(rgba, config)
    warp = None
    if config.framing == "body" and channel is not None:
        warp = frame_channel(channel, grey, config)
    x = downsample(grey, config, warp)
    # Checked on the small input, not the image: the image's 300 KB are
    # read once (by the grey conversion), and a difference the
    # downsampling averages away is one STSp cannot see either.
    if x.max() == x.min():
        return None, "all one colour"
    return x, None


def frame_channel(channel: SlowFeatureSegmenter, grey: np.ndarray, config):
    """The warp that frames ``grey`` as ``channel`` learned (None: as it
    is). The phase's framing is measured on its first frame that shows
    the demonstrator (at rest, where every schedule starts) and kept for
    the phase; the channel's first phase sets its reference
    (``mns_drake.perception.framing``)."""
    if channel.framing_seen_ is None:
        seen = measure_framing(grey)
        if seen is None:
            return None
        channel.framing_seen_ = seen
        if channel.framing_reference_ is None:
            channel.framing_reference_ = seen
    if channel.framing_warp_ is None:
        # False: measured, and no warp needed.
        warp = frame_warp(channel.framing_seen_, channel.framing_reference_,
                          grey.shape, zoom=config.framing_zoom)
        channel.framing_warp_ = False if warp is None else warp
    return None if channel.framing_warp_ is False else channel.framing_warp_


def preprocess(rgba: np.ndarray, config, warp=None) -> np.ndarray:
    """Image -> STSp input vector: grey, median filter, framing warp,
    downsample, [0, 1]."""
    return downsample(grey_frame(rgba, config), config, warp)


def grey_frame(rgba: np.ndarray, config) -> np.ndarray:
    """The image in grey, through the switching median filter if any."""
    grey = cv2.cvtColor(np.ascontiguousarray(rgba), cv2.COLOR_RGBA2GRAY)
    if config.median_filter:
        grey = switching_median(grey, config.median_filter)
    return grey


def impulses(grey: np.ndarray) -> np.ndarray:
    """Where salt-and-pepper noise wrote: pure black or white pixels with
    at most ``_IMPULSE_NEIGHBOURS`` of their 8 neighbours of their value
    (at density 0.3 an impulse has more by chance 1 time in 300). The rim
    of a black part of the robot is taken too: the self view is filtered
    in every phase (``stsp.self_view_median_filter``), so its channel
    learns the frames its denoised noisy copies give."""
    impulse = np.zeros(grey.shape, bool)
    for value in (0, 255):
        same = (grey == value).astype(np.uint8)
        neighbours = cv2.boxFilter(same, -1, (3, 3), normalize=False,
                                   borderType=cv2.BORDER_CONSTANT) - same
        impulse |= (same == 1) & (neighbours <= _IMPULSE_NEIGHBOURS)
    return impulse


def switching_median(grey: np.ndarray, size: int) -> np.ndarray:
    """An adaptive switching median filter: each impulse (``impulses``)
    takes the median of the clean pixels of its size x size
    window, the window grown by 2 until it holds one; every other pixel
    passes unchanged (a plain median also moves every edge, and the slow
    features notice). The median of the whole window, impulses included,
    leaves three times the frame-to-frame noise in STSp's 40 x 30 input
    at density 0.2 (5 times at 0.3), and that noise is what the change
    delta of Eq 12 sees (docs/scenario.md, "Noise"). An even count of
    clean pixels takes the mean of the middle two, rounded half to even."""
    impulse = impulses(grey)
    # Impulses (and the frame's outside) never vote: they sort past every
    # clean value.
    clean = grey.astype(np.uint16)
    clean[impulse] = _NO_VOTE
    out = grey.copy()
    pending = np.flatnonzero(impulse)
    while len(pending) and size <= _LARGEST_WINDOW:
        window = _sorted_windows(clean, pending, size)
        count = (window != _NO_VOTE).sum(axis=0)
        done = count > 0
        window, count = window[:, done], count[done]
        lower = np.take_along_axis(window, ((count - 1) // 2)[None], 0)[0]
        upper = np.take_along_axis(window, (count // 2)[None], 0)[0]
        total = lower + upper
        half = total >> 1
        out.ravel()[pending[done]] = half + (total & half & 1)
        pending, size = pending[~done], size + 2
    return out


def _sorted_windows(clean: np.ndarray, pixels: np.ndarray, size: int
                    ) -> np.ndarray:
    """The size x size windows of ``clean`` about ``pixels`` (flat
    indices), one column each, sorted down the columns. The 3 x 3 windows
    (all but a few of a frame's impulses) go through a sorting network on
    whole columns: numpy sorts many short rows one by one, ~3x slower."""
    r = size // 2
    width = clean.shape[1]
    padded = np.pad(clean, r, constant_values=_NO_VOTE).ravel()
    corner = pixels + (pixels // width) * 2 * r
    columns = [padded.take(corner + (i * (width + 2 * r) + j))
               for i in range(size) for j in range(size)]
    if size != 3:
        return np.sort(np.stack(columns), axis=0)
    for a, b in _NETWORK_3X3:
        low = np.minimum(columns[a], columns[b])
        np.maximum(columns[a], columns[b], out=columns[b])
        columns[a] = low
    return np.stack(columns)


def downsample(grey: np.ndarray, config, warp=None) -> np.ndarray:
    """A grey frame (framed by ``warp`` first, if given) area-downsampled
    to STSp's size, as a vector in [0, 1]. The warp comes after the
    median filter: resampled first, impulses smear into grey the filter
    no longer recognises."""
    if warp is not None:
        grey = apply_warp(grey, warp)
    small = cv2.resize(grey, (config.image_width, config.image_height),
                       interpolation=cv2.INTER_AREA)
    return small.astype(float).ravel() / 255.0


class STSp(LeafSystem):
    """One view's STSp channel (see the module docstring)."""

    def __init__(self, config, *, width: int, height: int, period: float,
                 view: str = "v0", channel: SlowFeatureSegmenter | None = None,
                 learning_image: bool = False,
                 body_part_labels: list[int] | None = None,
                 body_labels: list[int] | None = None,
                 detect_parts: bool = False):
        """``channel``: a learned channel to start from (a later phase's:
        see ``SlowFeatureSegmenter.frozen_copy``); default a new one.
        ``learning_image``: declare a second image input, what the
        channel's view-tolerant features learn from (a camera moving about
        this view's pose) while ``rgba_image`` is segmented; the channel
        must have a tolerant model. ``body_part_labels``: the label-image
        values of the demonstrator's ``body_parts.PARTS``; given, the
        view-tolerant features read (and learn) the body parts of the
        inputs ``label_image`` (and ``learning_label_image``) instead of
        the frames. ``body_labels``: the label-image values of all the
        demonstrator's bodies; given (with ``learning_image``), the
        channel's part detector learns from the input
        ``learning_depth_image`` and the learning label image.
        ``detect_parts``: the view-tolerant features read the body parts
        the channel's detector finds in the input ``depth_image`` (no
        label image)."""
        super().__init__()
        self._config = copy.deepcopy(config)
        self.view = view
        self._size = (height, width)
        self.DeclareAbstractInputPort("rgba_image",
                                      Value(ImageRgba8U(width, height)))
        self._learning_image = self.DeclareAbstractInputPort(
            "learning_image", Value(ImageRgba8U(width, height))) \
            if learning_image else None
        self._part_labels = None if body_part_labels is None \
            else list(body_part_labels)
        self._label_images = []
        if body_part_labels is not None:
            self._label_images = [self.DeclareAbstractInputPort(
                name, Value(ImageLabel16I(width, height)))
                for name in ["label_image"] + (
                    ["learning_label_image"] if learning_image else [])]
        self._depth_image = self.DeclareAbstractInputPort(
            "depth_image", Value(ImageDepth32F(width, height))) \
            if detect_parts else None
        self._learning_depth = None
        if body_labels is not None:
            if not learning_image or body_part_labels is None:
                raise ValueError("body_labels need a learning_image and "
                                 "body_part_labels")
            self._targets = part_targets(body_part_labels, body_labels)
            self._learning_depth = self.DeclareAbstractInputPort(
                "learning_depth_image", Value(ImageDepth32F(width, height)))
        channel = channel if channel is not None else make_channel(
            self._config)
        if detect_parts and channel.part_detector is None:
            raise ValueError("detect_parts needs a channel with a part "
                             "detector (make_varied_channel)")
        if (learning_image or body_part_labels is not None
                or detect_parts) and channel.tolerant_model is None:
            raise ValueError("a learning_image or body_part_labels need a "
                             "channel with a tolerant model "
                             "(make_channel's tolerant_dictionary)")
        self._state_index = self.DeclareAbstractState(Value(channel))
        self.DeclarePeriodicUnrestrictedUpdateEvent(period, 0.0, self._update)
        # The outputs are numeric state the update writes: a state output
        # port is served without a call into Python, which a logger on
        # every port of every view would otherwise make each frame.
        self._outputs = {}
        for name, value in self._output_values(channel).items():
            self._outputs[name] = self.DeclareDiscreteState(value)
            self.DeclareStateOutputPort(name, self._outputs[name])

    def _output_values(self, channel) -> dict:
        segmenter = channel.segmenter_
        features = np.zeros(self._config.n_components)
        if channel.features_ is not None:
            features[:len(channel.features_)] = channel.features_
        segments = segmenter.segments_
        start, end = segments[-1] if segments else (-1, -1)
        tolerant = {}
        if channel.tolerant_model is not None:
            tolerant["tolerant_slow_features"] = np.zeros(
                channel.tolerant_model.n_components)
            if channel.tolerant_features_ is not None:
                f = channel.tolerant_features_
                tolerant["tolerant_slow_features"][:len(f)] = f
        return {"slow_features": features, **tolerant,
                "significance_ratio": [min(channel.zeta_, ZETA_CAP)],
                "smoothed_significance_ratio": [segmenter.smoothed_],
                "segment_state": [segmenter.state_],
                "segment_index": [segmenter.segment_index],
                "last_segment": pack(Segment, count=len(segments),
                                     first=start, last=end)}

    def _step_on_body_parts(self, context, channel, x) -> None:
        # A view that does not show the torso and head leaves the
        # view-tolerant features as they were (and unlearned).
        if self._depth_image is not None:
            depth = self._depth_image.Eval(context).data[..., 0]
            seen_parts = centred_vector(channel.part_centroids(depth))
        else:
            seen_parts = body_part_vector(
                self._label_images[0].Eval(context).data, self._part_labels)
        learn_from = None
        if len(self._label_images) > 1 and channel.learning:
            labels = self._label_images[1].Eval(context).data[..., 0]
            learn_from = body_part_vector(labels, self._part_labels)
            if self._learning_depth is not None and channel.parts_due():
                channel.learn_parts(
                    self._learning_depth.Eval(context).data[..., 0],
                    self._targets[np.ascontiguousarray(labels, np.int16)
                                  .view(np.uint16)])
        seen = seen_parts is not None
        channel.step(x, learn_from=learn_from,
                     tolerant_x=seen_parts if seen else np.zeros(
                         BODY_PART_VALUES), tolerant_seen=seen)

    def _channel(self, context) -> SlowFeatureSegmenter:
        return context.get_abstract_state(self._state_index).get_value()

    def channel(self, context) -> SlowFeatureSegmenter:
        """The learned channel in ``context`` (read only)."""
        return self._channel(context)

    def _update(self, context, state):
        channel = state.get_mutable_abstract_state(self._state_index) \
            .get_mutable_value()
        x, problem = stsp_input(
            self.GetInputPort("rgba_image").Eval(context).data,
            self._config, self._size, channel)
        if problem is not None:
            channel.reject()
        elif self._part_labels is not None or \
                self._depth_image is not None:
            self._step_on_body_parts(context, channel, x)
        else:
            learn_from = None
            if self._learning_image is not None and channel.learning:
                # Framed as the view itself is; an unusable frame leaves
                # the view's own frame to learn from.
                learn_from, _ = stsp_input(
                    self._learning_image.Eval(context).data, self._config,
                    self._size, channel)
            channel.step(x, learn_from)
        for name, value in self._output_values(channel).items():
            state.get_mutable_discrete_state(self._outputs[name]) \
                .SetFromVector(value)
