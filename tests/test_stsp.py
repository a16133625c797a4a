"""The STSp LeafSystem and its stream on synthetic video."""

import copy
import dataclasses
import unittest

import cv2
import numpy as np
from pydrake.common.value import Value
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder, LeafSystem
from pydrake.systems.sensors import ImageLabel16I, ImageRgba8U

from mns_drake.areas.stsp import (
    STSp,
    impulses,
    make_channel,
    make_feature_model,
    preprocess,
    stsp_input,
    switching_median,
)
from mns_drake.learning.feature_stream import SlowFeatureSegmenter
from mns_drake.learning.segmentation import (
    EpisodicSegmenter,
    raw_frame_changes,
    segment_stream,
)
from mns_drake.outputs.scoring.metrics import segmentation_scores
from mns_drake.perception.body_parts import body_part_vector
from mns_drake.scenario import IncKsfa, LinearSfa, Pca, STSpConfig

W, H, FPS = 80, 60, 30.0
MOVES = [(20, 40), (70, 95)]     # frames in which the square moves


class MovingSquare(LeafSystem):
    """A grey square that slides right during MOVES, still otherwise;
    ``bad`` frames come out all black (a dead camera)."""

    def __init__(self, bad=()):
        super().__init__()
        self._bad = set(bad)
        self.DeclareAbstractOutputPort(
            "rgba_image", lambda: Value(ImageRgba8U(W, H)), self._calc)

    @staticmethod
    def position(frame):
        x = 10.0
        for s, e in MOVES:
            x += 25.0 * np.clip((frame - s) / (e - s), 0, 1)
        return x

    def _calc(self, context, output):
        frame = int(round(context.get_time() * FPS))
        image = np.full((H, W, 4), 60, np.uint8)
        x = self.position(frame)
        x0 = int(np.floor(x))
        image[20:40, x0:x0 + 12, :3] = 220
        # Sub-pixel motion shows in the column the edge is crossing.
        image[20:40, x0 + 12, :3] = 60 + int(160 * (x - x0))
        if frame in self._bad:
            image[:] = 0
        output.get_mutable_value().mutable_data[:] = image


def build(config, bad=()):
    builder = DiagramBuilder()
    source = builder.AddSystem(MovingSquare(bad))
    stsp = builder.AddSystem(STSp(config, width=W, height=H, period=1 / FPS))
    builder.Connect(source.get_output_port(), stsp.get_input_port())
    return builder.Build(), stsp


class TestSTSpArea(unittest.TestCase):
    def setUp(self):
        self.config = STSpConfig(image_width=40, image_height=30,
                                 warm_up_frames=30,
                                 features=IncKsfa(gamma=0.5))

    def test_finds_the_movements_of_a_synthetic_video(self):
        diagram, stsp = build(self.config)
        simulator = Simulator(diagram)
        simulator.AdvanceTo(130 / FPS)
        context = stsp.GetMyContextFromRoot(simulator.get_context())
        channel = stsp.channel(context)
        self.assertEqual(channel.n_frames_, 130)
        scores = segmentation_scores(MOVES, channel.segmenter_.segments_)
        self.assertEqual(scores["boundary_f1"], 1.0,
                         channel.segmenter_.segments_)
        self.assertEqual(stsp.GetOutputPort("segment_index").Eval(context)[0],
                         2)
        self.assertEqual(stsp.GetOutputPort("slow_features").Eval(
            context).shape, (self.config.n_components,))

    def test_learned_model_lives_in_the_context(self):
        diagram, stsp = build(self.config)
        simulator = Simulator(diagram)
        fresh = diagram.CreateDefaultContext()
        simulator.AdvanceTo(50 / FPS)
        learned = stsp.channel(stsp.GetMyContextFromRoot(
            simulator.get_context()))
        self.assertEqual(learned.n_frames_, 50)
        self.assertEqual(stsp.channel(stsp.GetMyContextFromRoot(fresh))
                         .n_frames_, 0)
        self.assertFalse(any(k.endswith("_") for k in vars(stsp)))
        # Simulating again from a fresh context gives the same model.
        again = Simulator(diagram)
        again.AdvanceTo(50 / FPS)
        np.testing.assert_array_equal(
            stsp.channel(stsp.GetMyContextFromRoot(again.get_context()))
            .model.W_, learned.model.W_)

    def test_a_copy_is_independent_of_its_original(self):
        channel = make_channel(self.config)
        rng = np.random.default_rng(0)
        for _ in range(40):
            channel.step(rng.uniform(size=1200))
        twin = copy.deepcopy(channel)
        W, frames = twin.model.W_.copy(), twin.n_frames_
        for _ in range(40):
            channel.step(rng.uniform(size=1200))
        np.testing.assert_array_equal(twin.model.W_, W)
        self.assertEqual(twin.n_frames_, frames)
        self.assertFalse(np.array_equal(channel.model.W_, W))

    def test_view_tolerant_features_read_the_label_images_body_parts(self):
        # body_part_labels: the tolerant model reads the body parts of
        # label_image and learns those of learning_label_image; a label
        # image without the torso holds the features.
        channel = make_channel(self.config, tolerant_dictionary=20,
                               tolerant_block_frames=5, tolerant_gamma=1.0,
                               tolerant_input="body_parts")
        labels = [1, 2, 3, 4, 5, 6]
        stsp = STSp(self.config, width=W, height=H, period=1 / FPS,
                    channel=channel, learning_image=True,
                    body_part_labels=labels)
        self.assertEqual(
            [stsp.get_input_port(i).get_name()
             for i in range(stsp.num_input_ports())],
            ["rgba_image", "learning_image", "label_image",
             "learning_label_image"])
        context = stsp.CreateDefaultContext()

        def figure(arm, torso=True):
            image = ImageLabel16I(W, H)
            a = image.mutable_data
            a[:] = 0
            if torso:
                a[25:40, 35:45] = 1
            a[15:22, 37:43] = 2                       # head
            a[25:30, 30:34] = 3                       # left arm
            a[30:35, 30:34] = 4
            a[25 - arm:30 - arm, 46:50] = 5           # right arm
            a[30 - 2 * arm:35 - 2 * arm, 46:50] = 6
            return image

        square = ImageRgba8U(W, H)
        square.mutable_data[:] = 60
        square.mutable_data[20:40, 20:32, :3] = 220
        stsp.get_input_port(0).FixValue(context, square)
        stsp.get_input_port(1).FixValue(context, square)
        simulator = Simulator(stsp, context)
        seen, learned = [], []
        for k in range(12):
            arm = k % 6
            stsp.get_input_port(2).FixValue(context, figure(arm))
            stsp.get_input_port(3).FixValue(context, figure(arm + 2))
            seen.append(body_part_vector(figure(arm).data, labels))
            learned.append(body_part_vector(figure(arm + 2).data, labels))
            simulator.AdvanceTo((k + 0.5) / FPS)   # frame k's update
        t = make_feature_model(dataclasses.replace(
            self.config, features=IncKsfa(gamma=1.0, max_dictionary=20)))
        t.partial_fit(np.array(learned[:5]))
        t.partial_fit(np.array(learned[5:10]))
        out = stsp.GetOutputPort("tolerant_slow_features").Eval(context)
        np.testing.assert_allclose(
            out[:len(t.W_[0])], (t.expand(seen[-1][None])[0] - t.mean_)
            @ t.W_)
        stsp.get_input_port(2).FixValue(context, figure(0, torso=False))
        simulator.AdvanceTo(12.5 / FPS)
        np.testing.assert_array_equal(
            stsp.GetOutputPort("tolerant_slow_features").Eval(context), out)

    def test_bad_frames_are_skipped_counted_and_never_learned(self):
        diagram, stsp = build(self.config, bad=(60, 61))
        simulator = Simulator(diagram)
        context = stsp.GetMyContextFromRoot(simulator.get_context())
        simulator.AdvanceTo(59.5 / FPS)
        before = copy.deepcopy(stsp.channel(context))
        simulator.AdvanceTo(61.5 / FPS)
        after = stsp.channel(context)
        self.assertEqual(after.rejected_frames_, 2)
        self.assertEqual(after.n_frames_, before.n_frames_ + 2)
        self.assertEqual(after.model.n_samples_seen_,
                         before.model.n_samples_seen_)
        np.testing.assert_array_equal(after.model.W_, before.model.W_)
        np.testing.assert_array_equal(after.last_frame_, before.last_frame_)
        self.assertEqual(len(after.pending_), len(before.pending_))
        simulator.AdvanceTo(130 / FPS)
        scores = segmentation_scores(
            MOVES, stsp.channel(context).segmenter_.segments_)
        self.assertEqual(scores["boundary_f1"], 1.0)

    def test_frame_problems(self):
        def problem(rgba):
            return stsp_input(rgba, self.config, (H, W))[1]

        ok = np.zeros((H, W, 4), np.uint8)
        ok[:8, :8] = 90
        x, why = stsp_input(ok, self.config, (H, W))
        self.assertIsNone(why)
        np.testing.assert_array_equal(x, preprocess(ok, self.config))
        self.assertEqual(problem(np.zeros((0, 0, 4), np.uint8)), "empty")
        self.assertIn("size", problem(ok[:10]))
        self.assertEqual(problem(np.zeros((H, W, 4), np.uint8)),
                         "all one colour")
        # One faint pixel is averaged away: STSp would see a blank frame.
        faint = np.zeros((H, W, 4), np.uint8)
        faint[0, 0] = 1
        self.assertEqual(problem(faint), "all one colour")

    def test_every_feature_block_segments(self):
        for block in (LinearSfa(), Pca()):
            config = STSpConfig(image_width=40, image_height=30,
                                features=block, warm_up_frames=30)
            diagram, stsp = build(config)
            simulator = Simulator(diagram)
            simulator.AdvanceTo(130 / FPS)
            channel = stsp.channel(stsp.GetMyContextFromRoot(
                simulator.get_context()))
            scores = segmentation_scores(MOVES, channel.segmenter_.segments_)
            self.assertGreaterEqual(scores["boundary_f1"], 0.75, block)

    def test_switching_median_removes_impulses_and_keeps_a_clean_frame(self):
        rng = np.random.default_rng(0)
        rgba = np.full((H, W, 4), 140, np.uint8)
        rgba[H // 4:3 * H // 4, W // 3:2 * W // 3, :3] = 40     # a body
        config = dataclasses.replace(self.config, median_filter=3)
        clean = preprocess(rgba, self.config)
        np.testing.assert_array_equal(preprocess(rgba, config), clean)
        noisy = rgba.copy()
        u = rng.random((H, W))
        noisy[u < 0.1, :3] = 0
        noisy[(u >= 0.1) & (u < 0.2), :3] = 255
        raw = np.abs(preprocess(noisy, self.config) - clean).mean()
        filtered = np.abs(preprocess(noisy, config) - clean).mean()
        self.assertGreater(raw, 0.02)
        self.assertLess(filtered, raw / 20)

    def test_preprocess(self):
        rgba = np.zeros((H, W, 4), np.uint8)
        rgba[:, W // 2:, :3] = 255
        x = preprocess(rgba, self.config)
        self.assertEqual(x.shape, (40 * 30,))
        self.assertAlmostEqual(x.min(), 0.0)
        self.assertAlmostEqual(x.max(), 1.0)


class TestEpisodicSegmenter(unittest.TestCase):
    def test_eq13_significance_ratio(self):
        seg = EpisodicSegmenter(tau=0.5, tau_end=0.5)
        seg.update(0.0)
        self.assertEqual(seg.update(2.0), np.inf)     # the first change
        self.assertAlmostEqual(seg.update(1.0), 2 * 1.0 / 2.0)
        self.assertAlmostEqual(seg.update(3.0), 3 * 3.0 / 3.0)

    def test_the_papers_rule_without_look_ahead(self):
        """look_ahead 0, tau == tau_end: zeta itself against one threshold
        (the paper's Eq 13 rule); a run shorter than min_frames is
        dropped."""
        deltas = np.zeros(60)
        deltas[10:30] = 1.0
        deltas[45:48] = 1.0            # too short to keep
        _, segments = segment_stream(deltas, tau=0.1, tau_end=0.1,
                                     look_ahead=0, valley_frames=0,
                                     min_frames=6)
        self.assertEqual(segments, [(10, 29)])

    def test_smoothing_bridges_a_dip_and_ignores_a_blip(self):
        """One frame without change inside a movement is no end, and one
        frame of change in a still stretch is no start, once zeta is
        smoothed over five frames; without the look-ahead both are."""
        deltas = np.zeros(80)
        deltas[10:40] = 1.0
        deltas[25] = 0.05              # an edge that crossed no pixel
        deltas[60] = 1.0               # a one-frame blip
        _, plain = segment_stream(deltas, tau=0.1, tau_end=0.1,
                                  look_ahead=0, min_frames=1)
        self.assertEqual(plain, [(10, 24), (26, 39), (60, 60)])
        _, smoothed = segment_stream(deltas, tau=0.1, tau_end=0.3,
                                     look_ahead=2, min_frames=6)
        self.assertEqual(len(smoothed), 1)
        # An abrupt stop is found up to look_ahead frames early: the still
        # frames after it weigh on the last ones (real arms slow down).
        (start, end), = smoothed
        self.assertEqual(start, 10)
        self.assertIn(end, (37, 38, 39))

    def test_a_raise_and_the_lower_right_after_it_are_two(self):
        """A raise turning into its lower without a pause: the change falls
        to a sliver of the movement's but never to zero. One low threshold
        (what starts primitives early) merges them; the end threshold
        splits them at the turn."""
        t = np.arange(100)
        speed = np.where(t < 50, np.sin(np.pi * (t - 10) / 40),
                         np.sin(np.pi * (t - 50) / 40))
        speed[(t < 10) | (t > 90)] = 0.0
        deltas = speed ** 2 + 1e-3 * ((t >= 10) & (t <= 90))
        _, one = segment_stream(deltas, tau=1e-3, tau_end=1e-3,
                                look_ahead=0, valley_frames=0)
        self.assertEqual(one, [(10, 90)])
        _, two = segment_stream(deltas, tau=1e-3, tau_end=2e-2,
                                look_ahead=2)
        self.assertEqual(len(two), 2)
        (s1, e1), (s2, e2) = two
        for found, true in ((s1, 10), (e1, 49), (s2, 50), (e2, 90)):
            self.assertLessEqual(abs(found - true), 2)

    def test_a_turn_that_stays_visible_is_split_at_its_valley(self):
        """From behind, an overhead arm turning from its raise into its
        lower keeps changing the image: zeta stays above tau_end through
        the turn but falls to a few per cent of the movement's. The valley
        split ends the raise before the turn and starts the lower after
        it; without it they are one primitive. A shallower dip (to 1 % of
        the peak change, not 0.25 %) is no valley."""
        t = np.arange(70)
        speed = np.where(t < 30, np.sin(np.pi * (t - 10) / 20),
                         np.sin(np.pi * (t - 30) / 20))
        moving = (t >= 10) & (t <= 50)
        turn = np.where(moving, np.maximum(speed, 0.05), 0.0)
        _, split = segment_stream(turn ** 2)
        self.assertEqual(split, [(9, 29), (31, 49)])
        _, merged = segment_stream(turn ** 2, valley_frames=0)
        self.assertEqual(merged, [(9, 49)])
        shallow = np.where(moving, np.maximum(speed, 0.1), 0.0)
        _, one = segment_stream(shallow ** 2)
        self.assertEqual(one, [(9, 49)])

    def test_bad_thresholds_are_refused(self):
        with self.assertRaisesRegex(ValueError, "tau <= tau_end"):
            EpisodicSegmenter(tau=0.01, tau_end=0.001)
        with self.assertRaisesRegex(ValueError, "look_ahead"):
            EpisodicSegmenter(look_ahead=-1)
        with self.assertRaisesRegex(ValueError, "valley_ratio"):
            EpisodicSegmenter(valley_ratio=1.5)

    def test_the_noise_floor_is_taken_off(self):
        """A noisy stream's change never falls to zero: without the floor
        nothing ever ends; with it the two movements are found. On a
        clean stream (still frames do not change) the floor is 0 and
        changes nothing."""
        rng = np.random.default_rng(0)
        clean = np.zeros(200)
        clean[30:70] = clean[110:150] = 2.0
        noisy = clean + rng.chisquare(16, 200) / 16 * 0.6
        kwargs = dict(valley_frames=0)
        _, without = segment_stream(noisy, **kwargs)
        self.assertEqual(without, [])
        _, found = segment_stream(noisy, noise_floor_factor=3.0, **kwargs)
        self.assertEqual(len(found), 2)
        for (s, e), (ts, te) in zip(found, [(30, 69), (110, 149)]):
            self.assertLessEqual(abs(s - ts), 3)
            self.assertLessEqual(abs(e - te), 3)
        self.assertEqual(segment_stream(clean, noise_floor_factor=3.0,
                                        **kwargs)[1],
                         segment_stream(clean, **kwargs)[1])
        with self.assertRaisesRegex(ValueError, "noise_floor"):
            EpisodicSegmenter(noise_floor_factor=-1)

    def test_raw_frame_changes(self):
        frames = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 2.0]])
        np.testing.assert_allclose(raw_frame_changes(frames), [0, 1, 4])

    def test_rejects_bad_delta_and_keeps_state(self):
        seg = EpisodicSegmenter()
        seg.update(1.0)
        with self.assertRaises(ValueError):
            seg.update(float("nan"))
        self.assertEqual((seg.n_frames_, seg.sum_delta_), (1, 1.0))


if __name__ == "__main__":
    unittest.main()


class Identity:
    """Features that are the frame itself (a feature block of the
    contract, for the segmentation alone)."""
    n_components = 4

    def __init__(self):
        self.mean_, self.W_ = np.zeros(4), np.eye(4)

    def partial_fit(self, X):
        return self

    def expand(self, X):
        return np.asarray(X, float)

    def is_novel(self, x):
        return False


class TestNoisyStream(unittest.TestCase):
    TRUTH = [(30, 69), (110, 149)]

    def frames(self, sigma):
        t = np.arange(200)
        position = sum(np.clip((t - s + 1) / (e - s + 1), 0, 1)
                       for s, e in self.TRUTH)
        rng = np.random.default_rng(0)
        return 4 * np.outer(position, np.ones(4)) + rng.normal(
            0, sigma, (200, 4))

    def test_the_change_over_more_frames_finds_noisy_movements(self):
        """Features with new noise at every frame: the change between
        consecutive frames is mostly noise and its segments are wrong;
        taken from t - 2 to t + 2 (per frame) it finds both movements. A
        frozen copy keeps the clean stream's mean change, as in recall."""
        learned = SlowFeatureSegmenter(Identity(), noise_floor_factor=3.0)
        for x in self.frames(0.0):
            learned.step(x)
        self.assertEqual(learned.segmenter_.segments_,
                         [(29, 69), (110, 149)])
        f1 = {}
        for h in (0, 2):
            channel = learned.frozen_copy(change_half_width=h)
            for x in self.frames(0.1):
                channel.step(x)
            found = channel.segmenter_.segments_
            f1[h] = segmentation_scores(self.TRUTH, found)["boundary_f1"]
            # Frames keep their numbers: the features of frame t are
            # reported at frame t, whatever h.
            np.testing.assert_array_equal(channel.features_,
                                          self.frames(0.1)[-1])
        self.assertLess(f1[0], 0.5)
        self.assertEqual(f1[2], 1.0)

    def test_the_switching_median_is_the_median_of_clean_neighbours(self):
        # Against the filter written pixel by pixel: an impulse takes the
        # median (np.median, rounded half to even) of the clean pixels of
        # the smallest window about it that holds one, inside the frame.
        rng = np.random.default_rng(3)
        for trial in range(60):
            h, w = rng.integers(3, 25, 2)
            grey = rng.integers(0, 256, (h, w)).astype(np.uint8)
            u = rng.random((h, w))
            density = rng.uniform(0.1, 0.95)
            grey[u < density / 2] = 0
            grey[(u >= density / 2) & (u < density)] = 255
            size = int(rng.choice([3, 5]))
            impulse = impulses(grey)
            expected = grey.copy()
            for y, x in zip(*np.nonzero(impulse)):
                for k in range(size, 16, 2):
                    r = k // 2
                    box = (slice(max(y - r, 0), y + r + 1),
                           slice(max(x - r, 0), x + r + 1))
                    votes = grey[box][~impulse[box]]
                    if len(votes):
                        expected[y, x] = np.rint(np.median(votes))
                        break
            with self.subTest(trial=trial, size=size):
                np.testing.assert_array_equal(switching_median(grey, size),
                                              expected)

    def test_the_switching_median_leaves_little_noise(self):
        rng = np.random.default_rng(0)
        clean = np.full((120, 160), 90, np.uint8)
        clean[30:90, 40:70] = 200
        # A frame with no pure black or white passes unchanged; a black
        # part (a block of them) keeps all but its rim.
        self.assertTrue(np.array_equal(switching_median(clean, 3), clean))
        block = clean.copy()
        block[60:68, 100:140] = 0
        self.assertTrue(np.all(switching_median(block, 3)[61:67, 101:139]
                               == 0))
        # What noise leaves, at STSp's 40 x 30: against the filtered clean
        # frame (the rim is lost either way), and against the median of
        # the whole window (impulses voting too).
        reference = switching_median(block, 3)
        for density, most in ((0.2, 1.5), (0.3, 2.0)):
            u = rng.random(block.shape)
            noisy = block.copy()
            noisy[u < density / 2] = 0
            noisy[(u >= density / 2) & (u < density)] = 255

            def error(grey):
                small = [cv2.resize(g, (40, 30), interpolation=cv2.INTER_AREA)
                         .astype(float) for g in (grey, reference)]
                return np.sqrt(np.mean((small[0] - small[1]) ** 2))
            whole_window = np.where((noisy == 0) | (noisy == 255),
                                    cv2.medianBlur(noisy, 3), noisy)
            with self.subTest(density=density):
                left = error(switching_median(noisy, 3))
                self.assertLess(left, most)
                self.assertGreater(error(whole_window), 1.5 * left)


def _count_fits(model):
    """Counts ``model.partial_fit``'s calls (and those of its copies); the
    counter's ``sizes`` are the blocks' frames."""
    calls = []
    fit = type(model).partial_fit

    def counted(self, X):
        calls.append(len(X))
        return fit(self, X)
    model.__class__ = type("Counted", (type(model),),
                           {"partial_fit": counted})

    def count():
        return len(calls)
    count.sizes = calls
    return count


def _square_frames(config, n=130):
    """STSp frames (``config``'s) of the square moving across the image."""
    frames = []
    for frame in range(n):
        image = np.full((H, W, 4), 60, np.uint8)
        x0 = int(MovingSquare.position(frame))
        image[20:40, x0:x0 + 12, :3] = 220
        frames.append(preprocess(image, config))
    return frames


class TestFrozenChannel(unittest.TestCase):
    def test_tolerant_features_learn_from_the_learning_frame(self):
        # Viewpoint variety: the tolerant features learn what the moving
        # camera sees (here: the square, higher up); the view's own frames
        # are segmented by features learned from them, as without it.
        config = STSpConfig(image_width=40, image_height=30,
                            warm_up_frames=30, features=IncKsfa(gamma=0.5),
                            framing="none")
        channel = make_channel(config, tolerant_dictionary=40)
        tolerant = dataclasses.replace(
            config, features=IncKsfa(gamma=0.5, max_dictionary=40))
        own, other = make_channel(config), make_channel(tolerant)
        # The tolerant model learns in the channel's blocks (one frame
        # during the warm-up, then block_frames), a novel frame included.
        t, block = make_feature_model(tolerant), []
        fits = _count_fits(channel.tolerant_model)
        features = []
        for frame in range(130):
            images = []
            for top in (20, 5):
                image = np.full((H, W, 4), 60, np.uint8)
                x0 = int(MovingSquare.position(frame))
                image[top:top + 20, x0:x0 + 12, :3] = 220
                images.append(preprocess(image, config))
            channel.step(images[0], learn_from=images[1])
            own.step(images[0])
            other.step(images[1])
            block.append(images[1])
            if len(block) >= (1 if frame < 30 else config.block_frames):
                t.partial_fit(np.array(block))
                block = []
            features.append(np.allclose(
                channel.tolerant_features_,
                (t.expand(images[0][None])[0] - t.mean_) @ t.W_)
                and np.array_equal(channel.features_, own.features_))
        self.assertEqual(fits(), 30 + 100 // config.block_frames)
        self.assertEqual(channel.segmenter_.segments_,
                         own.segmenter_.segments_)
        self.assertEqual(len(channel.segmenter_.segments_), 2)
        np.testing.assert_array_equal(channel.model.dictionary_,
                                      own.model.dictionary_)
        # The same dictionary as a model that learns each novel frame at
        # once.
        np.testing.assert_array_equal(channel.tolerant_model.dictionary_,
                                      other.model.dictionary_)
        self.assertEqual(len(channel.tolerant_model.dictionary_), 40)
        # The stream reports its own features and the tolerant ones of its
        # frame.
        self.assertTrue(all(features))
        frozen = channel.frozen_copy()
        self.assertEqual(frozen.tolerant_pending_, [])
        with self.assertRaisesRegex(ValueError, "learn_from has"):
            channel.step(images[0], learn_from=images[1][:10])
        with self.assertRaisesRegex(ValueError, "needs a tolerant_model"):
            own.step(images[0], learn_from=images[1])

    def test_tolerant_blocks_of_their_own_and_the_last_one_learned(self):
        # viewpoint_variety.block_frames: the tolerant model learns in its
        # own blocks from the first frame on, and the end of the phase
        # learns the last, partial one: every frame is learned, by as many
        # eigen-updates as whole blocks plus one, and the channel's own
        # features and segments are those of a channel without it.
        config = STSpConfig(image_width=40, image_height=30,
                            warm_up_frames=30, features=IncKsfa(gamma=0.5),
                            framing="none")
        channel = make_channel(config, tolerant_dictionary=40,
                               tolerant_block_frames=50)
        own = make_channel(config)
        sizes = _count_fits(channel.tolerant_model).sizes
        frames = _square_frames(config)
        for x in frames:
            channel.step(x, learn_from=x)
            own.step(x)
        self.assertEqual(sizes, [50, 50])
        self.assertEqual(len(channel.tolerant_pending_), 30)
        done = channel.end_of_phase()
        self.assertEqual(sizes, [50, 50, 30])
        self.assertEqual(done.tolerant_model.n_samples_seen_, 130)
        self.assertEqual(done.tolerant_pending_, [])
        # The channel itself is left as it was; a channel with nothing
        # pending is its own end.
        self.assertEqual(channel.tolerant_model.n_samples_seen_, 100)
        self.assertEqual(len(channel.tolerant_pending_), 30)
        self.assertIs(done.end_of_phase(), done)
        self.assertIs(own.end_of_phase(), own)
        np.testing.assert_array_equal(done.features_, own.features_)
        self.assertEqual(done.segmenter_.segments_, own.segmenter_.segments_)
        # Learned in one block or in three, the same frames give features
        # that agree (the dictionary grows frame by frame either way).
        whole = make_feature_model(dataclasses.replace(
            config, features=IncKsfa(gamma=0.5, max_dictionary=40)))
        whole.partial_fit(np.array(frames))
        np.testing.assert_array_equal(done.tolerant_model.dictionary_,
                                      whole.dictionary_)
        a = done.tolerant_model.transform(np.array(frames))
        b = whole.transform(np.array(frames))
        for k in range(a.shape[1]):
            self.assertGreater(abs(np.corrcoef(a[:, k], b[:, k])[0, 1]),
                               0.99, k)

    def test_tolerant_model_reads_an_input_of_its_own(self):
        # viewpoint_variety.tolerant_input: body_parts. The tolerant model
        # reads and learns other vectors than the frames (here 10 values
        # that follow the square), the frames segment as without it, and
        # a frame whose input could not be had holds its features and
        # learns nothing.
        config = STSpConfig(image_width=40, image_height=30,
                            warm_up_frames=30, features=IncKsfa(gamma=0.5),
                            framing="none")
        channel = make_channel(config, tolerant_dictionary=40,
                               tolerant_block_frames=50, tolerant_gamma=2.0,
                               tolerant_input="body_parts")
        self.assertEqual(channel.tolerant_model.gamma, 2.0)
        own = make_channel(config)
        t, block = make_feature_model(dataclasses.replace(
            config, features=IncKsfa(gamma=2.0, max_dictionary=40))), []
        frames = _square_frames(config)
        for k, x in enumerate(frames):
            v = np.full(10, MovingSquare.position(k) / W)
            v[::2] *= -1.0
            channel.step(x, learn_from=v + 0.1, tolerant_x=v)
            own.step(x)
            block.append(v + 0.1)
            if len(block) == 50:
                t.partial_fit(np.array(block))
                block = []
            if hasattr(t, "W_"):
                np.testing.assert_allclose(
                    channel.tolerant_features_,
                    (t.expand(v[None])[0] - t.mean_) @ t.W_)
        self.assertEqual(t.n_samples_seen_, 100)
        np.testing.assert_array_equal(channel.features_, own.features_)
        self.assertEqual(channel.segmenter_.segments_,
                         own.segmenter_.segments_)
        held, pending = channel.tolerant_features_.copy(), \
            len(channel.tolerant_pending_)
        channel.step(frames[0], learn_from=np.ones(10),
                     tolerant_x=np.zeros(10), tolerant_seen=False)
        np.testing.assert_array_equal(channel.tolerant_features_, held)
        self.assertEqual(len(channel.tolerant_pending_), pending)
        with self.assertRaisesRegex(ValueError, "learn_from has 3 values"):
            channel.step(frames[0], learn_from=np.ones(3),
                         tolerant_x=np.zeros(10))
        with self.assertRaisesRegex(ValueError, "needs a tolerant_model"):
            own.step(frames[0], tolerant_x=np.zeros(10))

    def test_a_frozen_channel_segments_but_learns_nothing(self):
        config = STSpConfig(image_width=40, image_height=30,
                            warm_up_frames=30, features=IncKsfa(gamma=0.5))
        channel = make_channel(config)
        frames = _square_frames(config)
        for x in frames:
            channel.step(x)
        frozen = channel.frozen_copy()
        self.assertFalse(frozen.learning)
        self.assertTrue(channel.learning)
        W_, dictionary = frozen.model.W_.copy(), \
            frozen.model.dictionary_.copy()
        for x in frames:
            frozen.step(x)
        np.testing.assert_array_equal(frozen.model.W_, W_)
        np.testing.assert_array_equal(frozen.model.dictionary_, dictionary)
        self.assertEqual(frozen.pending_, [])
        # It still segments a second pass of the same video, as a new
        # stream whose frames count from 0, and leaves the original's be.
        found = frozen.segmenter_.segments_
        self.assertEqual(segmentation_scores(MOVES, found)["boundary_f1"],
                         1.0, found)
        self.assertEqual(len(channel.segmenter_.segments_), 2)


class TestSegmentationComponents(unittest.TestCase):
    def test_more_features_segment_as_the_slowest_few_do(self):
        # The change (Eq 12) on the 4 slowest of 8 features is the change
        # of a channel of 4: the channel segments alike and outputs 8;
        # learning, and frozen over 2 h frames (a denoised stream's).
        config = STSpConfig(image_width=40, image_height=30,
                            warm_up_frames=30, features=IncKsfa(gamma=0.5),
                            framing="none", n_components=4)
        more = dataclasses.replace(config, n_components=8,
                                   segmentation_components=4)
        every = dataclasses.replace(more, segmentation_components=0)
        channels = [make_channel(c) for c in (config, more, every)]
        frames = _square_frames(config)
        for h in (None, 2):
            if h is not None:
                channels = [c.frozen_copy(change_half_width=h)
                            for c in channels]
            zetas = []
            for x in frames:
                for channel in channels:
                    channel.step(x)
                zetas.append([c.zeta_ for c in channels])
            # zeta is a ratio: inf where the mean change is still 0.
            zetas = np.nan_to_num(np.array(zetas), nan=-1.0, posinf=-2.0)
            few, many, every = channels
            with self.subTest(change_half_width=h):
                self.assertEqual(len(many.features_), 8)
                np.testing.assert_allclose(zetas[:, 1], zetas[:, 0],
                                           rtol=1e-6, atol=1e-12)
                self.assertEqual(many.segmenter_.segments_,
                                 few.segmenter_.segments_)
                # All 8 measure another change.
                self.assertGreater(np.max(np.abs(zetas[:, 2] - zetas[:, 0])),
                                   1e-3 * np.max(zetas[:, 0]))
