"""Body-centred framing (mns_drake/perception/framing.py), on drawn figures: no
pydrake."""

import unittest

import cv2
import numpy as np

from mns_drake.perception import framing

H, W = 240, 320
BACKGROUND = 150


def figure(arm_deg: float = 0.0) -> np.ndarray:
    """A grey stick figure at rest (arms down, or raised sideways by
    ``arm_deg``), its chest at the image centre, feet cut by the frame's
    bottom as the cameras' are."""
    img = np.full((H, W), BACKGROUND, np.uint8)
    cx, cy = W // 2, H // 2
    cv2.circle(img, (cx, cy - 55), 16, 220, -1)                # head
    cv2.rectangle(img, (cx - 22, cy - 38), (cx + 22, cy + 15), 40, -1)
    for side in (-1, 1):
        a = np.radians(arm_deg)
        shoulder = np.array([cx + side * 26, cy - 34])
        hand = shoulder + 60 * np.array([side * np.sin(a), np.cos(a)])
        cv2.line(img, tuple(int(v) for v in shoulder),
                 tuple(int(v) for v in hand), 200, 9)
        cv2.line(img, (cx + side * 12, cy + 15), (cx + side * 14, H + 40),
                 90, 12)                                       # legs
    return img


def lopsided(shift: int) -> np.ndarray:
    """The figure at rest seen a little from one side: the head and the
    arms shifted by ``shift`` pixels, the near arm farther out, the far
    one nearer the torso. Its silhouette's axis tilts (by 2.7 degrees at
    8 pixels) with no camera roll."""
    img = np.full((H, W), BACKGROUND, np.uint8)
    cx, cy = W // 2, H // 2
    cv2.circle(img, (cx + shift // 2, cy - 55), 16, 220, -1)
    cv2.rectangle(img, (cx - 22, cy - 38), (cx + 22, cy + 15), 40, -1)
    for side, offset in ((-1, 26 - shift), (1, 26 + shift)):
        cv2.line(img, (cx + side * offset, cy - 34),
                 (cx + side * offset, cy + 26), 200, 9)
        cv2.line(img, (cx + side * 12, cy + 15), (cx + side * 14, H + 40),
                 90, 12)
    return img


def warp(img, zoom=1.0, roll_deg=0.0):
    M = cv2.getRotationMatrix2D(((W - 1) / 2, (H - 1) / 2), roll_deg, zoom)
    return framing.apply_warp(img, M)


def small(img):
    return cv2.resize(img, (40, 30), interpolation=cv2.INTER_AREA) / 255.0


def salt_pepper(img, density, seed=0):
    u = np.random.default_rng(seed).random(img.shape)
    out = img.copy()
    out[u < density / 2] = 0
    out[(u >= density / 2) & (u < density)] = 255
    return out


class TestFraming(unittest.TestCase):
    def setUp(self):
        self.rest = figure()
        self.reference = framing.measure_framing(self.rest)

    def framed(self, seen_img, img):
        seen = framing.measure_framing(seen_img)
        M = framing.frame_warp(seen, self.reference, img.shape)
        return img if M is None else framing.apply_warp(img, M)

    def test_roll_of_an_upright_figure_is_zero(self):
        self.assertAlmostEqual(self.reference.roll_deg, 0.0, delta=0.5)

    def test_roll_is_measured_counterclockwise(self):
        for roll in (-10.0, 10.0, 20.0):
            seen = framing.measure_framing(warp(self.rest, roll_deg=roll))
            self.assertAlmostEqual(seen.roll_deg, roll, delta=1.0)

    def test_a_farther_or_nearer_camera_is_zoomed_back(self):
        # The registration finds the zoom that undoes the camera's.
        for zoom in (0.7, 0.8, 1.25):
            seen = framing.measure_framing(warp(self.rest, zoom))
            self.assertAlmostEqual(
                framing.best_zoom(seen, self.reference), 1 / zoom,
                delta=0.02 / zoom)

    def test_framed_frames_match_the_reference_view(self):
        # The same pose (arms raised) seen farther away and rolled: framed
        # by its rest frame, its STSp frame is the reference view's, far
        # closer than the raise moves it.
        raised = figure(arm_deg=90)
        move = np.sum((small(raised) - small(self.rest)) ** 2)
        for zoom, roll in ((0.8, 0.0), (1.0, 10.0), (0.8, -10.0)):
            as_is = warp(raised, zoom, roll)
            framed = self.framed(warp(self.rest, zoom, roll), as_is)
            before = np.sum((small(as_is) - small(raised)) ** 2)
            after = np.sum((small(framed) - small(raised)) ** 2)
            self.assertLess(after, 0.1 * move, (zoom, roll))
            self.assertLess(after, 0.1 * before, (zoom, roll))

    def test_a_foreshortened_figure_is_not_zoomed(self):
        # A camera higher or lower changes the body's height in the image,
        # not its width: no zoom registers that, and none is applied.
        squashed = framing.apply_warp(self.rest, np.array(
            [[1.0, 0.0, 0.0], [0.0, 0.88, 0.12 * (H - 1) / 2]]))
        seen = framing.measure_framing(squashed)
        zoom = framing.best_zoom(seen, self.reference)
        self.assertGreater(abs(zoom - 1), framing.MIN_ZOOM_CHANGE)
        self.assertGreater(framing.zoom_anisotropy(seen, self.reference,
                                                   zoom),
                           framing.MAX_ZOOM_ANISOTROPY)
        self.assertIsNone(framing.frame_warp(seen, self.reference,
                                             self.rest.shape))
        # Zoomed alike both ways, it is.
        seen = framing.measure_framing(warp(self.rest, 0.88))
        self.assertLessEqual(framing.zoom_anisotropy(
            seen, self.reference, framing.best_zoom(seen, self.reference)),
            framing.MAX_ZOOM_ANISOTROPY)
        self.assertIsNotNone(framing.frame_warp(seen, self.reference,
                                                self.rest.shape))

    def test_a_turn_of_the_axis_without_a_roll_is_not_undone(self):
        # Another azimuth tilts the silhouette's axis too (by up to 4
        # degrees 7.5 degrees from a trained camera): turning that back
        # registers the rest frame worse, so it is left; a rolled camera,
        # even by 2 degrees, is turned back.
        for shift in (8, 12, 16):
            seen = framing.measure_framing(lopsided(shift))
            self.assertGreater(abs(seen.roll_deg - self.reference.roll_deg),
                               2 * framing.MIN_ROLL_CHANGE_DEG, shift)
            self.assertIsNone(framing.frame_warp(seen, self.reference,
                                                 self.rest.shape), shift)
        for roll in (-2.0, 5.0):
            seen = framing.measure_framing(warp(self.rest, roll_deg=roll))
            M = framing.frame_warp(seen, self.reference, self.rest.shape)
            self.assertIsNotNone(M, roll)
            # Turned back: getRotationMatrix2D's angle, of -roll.
            self.assertAlmostEqual(np.degrees(np.arctan2(M[0, 1], M[0, 0])),
                                   -roll, delta=0.5)

    def test_the_learned_view_is_left_as_it_is(self):
        self.assertIsNone(framing.frame_warp(self.reference, self.reference,
                                             self.rest.shape))
        M = framing.frame_warp(self.reference, self.reference,
                               self.rest.shape, zoom=1.3)
        np.testing.assert_allclose(M[:, :2], 1.3 * np.eye(2))

    def test_noise_does_not_move_the_measure(self):
        seen = framing.measure_framing(salt_pepper(warp(self.rest, 0.8,
                                                        10.0), 0.3))
        self.assertAlmostEqual(seen.roll_deg, 10.0, delta=1.5)
        self.assertAlmostEqual(framing.best_zoom(seen, self.reference),
                               1 / 0.8, delta=0.04)

    def test_a_frame_without_a_figure_has_no_framing(self):
        self.assertIsNone(framing.measure_framing(
            np.full((H, W), BACKGROUND, np.uint8)))


if __name__ == "__main__":
    unittest.main()
