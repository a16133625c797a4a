"""The body-part input of view-tolerant features (perception/body_parts.py),
on drawn label images: no pydrake."""

import unittest

import cv2
import numpy as np

from mns_drake.perception.body_parts import (
    PARTS,
    SIZE,
    body_part_vector,
    part_centroids,
)

H, W = 240, 320
LABELS = [11, 12, 21, 22, 31, 32]        # PARTS' values in these images
BACKGROUND = 0


def label_image(arm_deg: float = 0.0, *, scale: float = 1.0,
                roll_deg: float = 0.0, hide_left_forearm: bool = False):
    """A label image of a figure at the image centre: torso, head, each
    arm's upper arm and forearm (the right one raised sideways by
    ``arm_deg``), drawn ``scale`` times as large and turned by
    ``roll_deg`` about the torso."""
    img = np.full((H, W), BACKGROUND, np.int16)
    c = np.array([W / 2, H / 2])
    t = np.radians(roll_deg)
    R = np.array([[np.cos(t), -np.sin(t)], [np.sin(t), np.cos(t)]])

    def at(p):
        return tuple(int(round(v)) for v in c + scale * (R @ np.asarray(p)))

    def limb(a, b, value, width):
        cv2.line(img, at(a), at(b), value, max(1, int(width * scale)))

    limb((0, -10), (0, 20), LABELS[0], 40)                   # torso
    cv2.circle(img, at((0, -45)), int(14 * scale), LABELS[1], -1)
    for side, upper, fore in ((1, LABELS[2], LABELS[3]),
                              (-1, LABELS[4], LABELS[5])):
        a = np.radians(arm_deg if side == -1 else 0.0)
        shoulder = np.array([side * 26.0, -15.0])
        direction = np.array([side * np.sin(a), np.cos(a)])
        elbow = shoulder + 30 * direction
        limb(shoulder, elbow, upper, 8)
        if not (side == 1 and hide_left_forearm):
            limb(elbow, elbow + 30 * direction, fore, 7)
    return img[..., None]


class TestBodyParts(unittest.TestCase):
    def test_vector_is_body_centred(self):
        """Distance (scale) and roll of the camera leave the vector as it
        was; the arm's raise changes it, on the raised arm's parts only."""
        rest = body_part_vector(label_image(), LABELS)
        self.assertEqual(rest.shape, (SIZE,))
        for kwargs in ({"scale": 1.5}, {"scale": 0.7},
                       {"roll_deg": 12.0}, {"roll_deg": -20.0}):
            np.testing.assert_allclose(
                body_part_vector(label_image(**kwargs), LABELS), rest,
                atol=0.03, err_msg=str(kwargs))
        raised = body_part_vector(label_image(arm_deg=90.0), LABELS)
        moved = np.abs(raised - rest).reshape(-1, 2).max(axis=1)
        # head, l_upper_arm, l_forearm stay; r_upper_arm, r_forearm move.
        self.assertTrue(np.all(moved[:3] < 0.03), moved)
        self.assertTrue(np.all(moved[3:] > 0.15), moved)
        # Up is image -y: the head is one unit straight above the torso.
        np.testing.assert_allclose(rest[:2], [0.0, -1.0], atol=1e-9)

    def test_hidden_part_takes_its_parent(self):
        c = part_centroids(label_image(hide_left_forearm=True), LABELS)
        i = PARTS.index
        np.testing.assert_array_equal(c[i("l_forearm")], c[i("l_upper_arm")])

    def test_no_torso_or_head(self):
        img = label_image()
        self.assertIsNone(body_part_vector(
            np.where(img == LABELS[0], BACKGROUND, img), LABELS))
        self.assertIsNone(body_part_vector(
            np.where(img == LABELS[1], BACKGROUND, img), LABELS))
        self.assertIsNone(body_part_vector(
            np.full((H, W, 1), BACKGROUND, np.int16), LABELS))


if __name__ == "__main__":
    unittest.main()
