"""Body-centred framing of STSp's input: the demonstrator's size and roll.

A camera at another distance shows the demonstrator larger or smaller, and
a rolled camera shows it tilted; either moves every pixel of STSp's 40 x 30
frame, so a view's learned features see nothing they know. Every phase
starts with the demonstrator at rest, and the cameras fixate it (its chest
is the image centre). A channel keeps the first frame of the phase it
learned in (``FramingReference``: the frame, small, and the roll of the
demonstrator's silhouette); a later phase's frames are turned about the
image centre by the change of the silhouette's roll, and zoomed by the
factor that best registers its first frame with the reference one
(``frame_warp``), before downsampling. The silhouette's axis also turns
with the camera's azimuth, so a turn is applied only when it registers
the rest frame better than none; the cameras fixate the demonstrator, so
no shift is registered. What registration buys is measured in
docs/view_invariance.md, "1. Body-centred framing".

Pure numpy and OpenCV.
"""

from __future__ import annotations

import typing

import cv2
import numpy as np

# A pixel is the demonstrator's where its grey differs from the background
# by more than this (0-255).
FOREGROUND_TOLERANCE = 12
# The size frames are registered at (columns, rows): fine enough for a
# zoom to 1 %, cheap enough to try a few hundred zooms once a phase.
REGISTRATION_SIZE = (80, 60)
# The zooms tried: from a camera at twice the distance to one at half.
ZOOM_RANGE = (0.5, 2.0)
# Framing changes smaller than these are left alone: resampling a frame
# blurs it more than a 2 % zoom or a 1 degree turn moves it, and it would
# smear salt-and-pepper impulses the median filter has not removed.
MIN_ZOOM_CHANGE = 0.02
# A rest frame is zoomed only when the best horizontal and vertical zooms
# agree within this (as log ratio): the rest frames then differ by a zoom
# alone, as another distance makes them. Another elevation or azimuth
# foreshortens the body, and an isotropic zoom there does harm
# (docs/view_invariance.md, "1. Body-centred framing"), so a camera both
# nearer and elsewhere is not zoomed.
MAX_ZOOM_ANISOTROPY = 0.03
MIN_ROLL_CHANGE_DEG = 1.0


class FramingReference(typing.NamedTuple):
    """The demonstrator at rest as one camera framed it: the frame
    (``REGISTRATION_SIZE``, grey in [0, 1], impulses removed) and the roll
    of its silhouette (degrees from the vertical, counterclockwise on
    screen). A tuple, so that a model file holds it as one."""
    frame: np.ndarray
    roll_deg: float


def _clean(grey: np.ndarray) -> np.ndarray:
    # A 5 x 5 median removes salt-and-pepper impulses up to densities of
    # about 0.4, so a noisy frame is measured as the clean one would be.
    return cv2.medianBlur(np.ascontiguousarray(grey), 5)


def silhouette(grey: np.ndarray) -> np.ndarray:
    """The foreground mask of a grey frame: pixels that differ from the
    background (the median of the frame's border), impulses removed."""
    clean = _clean(grey)
    return np.abs(clean.astype(np.int16) - _border(clean)) \
        > FOREGROUND_TOLERANCE


def _border(grey: np.ndarray) -> float:
    return float(np.median(np.concatenate(
        [grey[0], grey[-1], grey[:, 0], grey[:, -1]])))


def silhouette_roll(mask: np.ndarray) -> float:
    """The principal axis of a mask's second moments, in degrees from the
    image's vertical (positive: turned counterclockwise on screen)."""
    ys, xs = np.nonzero(mask)
    x, y = xs - xs.mean(), ys - ys.mean()
    mu20, mu02, mu11 = np.mean(x * x), np.mean(y * y), np.mean(x * y)
    return float(0.5 * np.degrees(np.arctan2(2 * mu11, mu02 - mu20)))


def measure_framing(grey: np.ndarray) -> FramingReference | None:
    """A frame's ``FramingReference``, or None when it shows too little of
    the demonstrator (under 1 % of its pixels) to tell."""
    mask = silhouette(grey)
    if mask.mean() < 0.01:
        return None
    small = cv2.resize(_clean(grey), REGISTRATION_SIZE,
                       interpolation=cv2.INTER_AREA).astype(float) / 255.0
    return FramingReference(small, silhouette_roll(mask))


def _warp_matrix(shape, zoom: float, turn_deg: float) -> np.ndarray:
    h, w = shape
    # A positive roll is a silhouette turned counterclockwise; the turn
    # back is clockwise, a negative angle for getRotationMatrix2D.
    return cv2.getRotationMatrix2D(((w - 1) / 2, (h - 1) / 2), -turn_deg,
                                   zoom)


def _registration_error(seen: FramingReference, reference: FramingReference,
                        zx: float, zy: float) -> float:
    """Squared difference of ``seen``'s frame, turned upright as the
    reference and zoomed by (zx, zy) about the centre, and the
    reference's."""
    h, w = seen.frame.shape
    M = np.vstack([_warp_matrix((h, w), 1.0,
                                seen.roll_deg - reference.roll_deg),
                   [0.0, 0.0, 1.0]])
    S = np.array([[zx, 0.0, (1 - zx) * (w - 1) / 2],
                  [0.0, zy, (1 - zy) * (h - 1) / 2]])
    warped = cv2.warpAffine(seen.frame, S @ M, (w, h),
                            flags=cv2.INTER_LINEAR,
                            borderMode=cv2.BORDER_CONSTANT,
                            borderValue=_border(seen.frame))
    return float(np.sum((warped - reference.frame) ** 2))


def best_zoom(seen: FramingReference, reference: FramingReference) -> float:
    """The zoom about the image centre that, after turning ``seen`` upright
    as ``reference``, registers its frame best with the reference's (least
    squared difference; a coarse search, then a fine one)."""
    seen, reference = FramingReference(*seen), FramingReference(*reference)

    def error(zoom):
        return _registration_error(seen, reference, zoom, zoom)

    zooms = np.exp(np.linspace(*np.log(ZOOM_RANGE), 71))
    best = min(zooms, key=error)
    fine = best * np.exp(np.linspace(-0.02, 0.02, 9))
    return float(min(fine, key=error))


def zoom_anisotropy(seen: FramingReference, reference: FramingReference,
                    zoom: float) -> float:
    """|log(zx / zy)| of the horizontal and vertical zooms that register
    ``seen``'s rest frame best with the reference's (each searched within
    30 % of ``zoom`` in steps of 1 %, one axis at a time, twice): near 0
    when the frames differ by a zoom (a camera nearer or farther), larger
    when the body looks otherwise different (a camera higher or lower
    changes its height in the image, not its width; another azimuth its
    width)."""
    seen, reference = FramingReference(*seen), FramingReference(*reference)
    zs = zoom * np.exp(np.linspace(-0.3, 0.3, 61))
    zx = zy = zoom
    for _ in range(2):
        zx = min(zs, key=lambda a: _registration_error(seen, reference,
                                                       a, zy))
        zy = min(zs, key=lambda b: _registration_error(seen, reference,
                                                       zx, b))
    # Rounded to well under the search's 1 % steps: three steps are 0.03,
    # within MAX_ZOOM_ANISOTROPY, not a rounding error above it.
    return round(float(abs(np.log(zx / zy))), 6)


def frame_warp(seen: FramingReference, reference: FramingReference,
               shape, zoom: float = 1.0) -> np.ndarray | None:
    """The 2 x 3 affine map (for ``apply_warp``) that frames a frame of
    ``shape`` framed as ``seen`` as ``reference`` was, then zooms by
    ``zoom`` about the centre; None when the whole is within
    ``MIN_ZOOM_CHANGE`` and ``MIN_ROLL_CHANGE_DEG`` of the identity (the
    frame is used as it is)."""
    seen, reference = FramingReference(*seen), FramingReference(*reference)
    turn = seen.roll_deg - reference.roll_deg
    if abs(turn) < MIN_ROLL_CHANGE_DEG:
        turn = 0.0
    if seen.frame is not reference.frame:
        registered = best_zoom(seen, reference)
        if abs(registered - 1) < MIN_ZOOM_CHANGE or zoom_anisotropy(
                seen, reference, registered) > MAX_ZOOM_ANISOTROPY:
            registered = 1.0            # no zoom is applied
        zoom *= registered
        # The silhouette's axis turns with the camera's azimuth too (by up
        # to 4 degrees within 7.5 of it): only a turn that registers the
        # rest frame better than none is a roll of the camera.
        upright = FramingReference(seen.frame, reference.roll_deg)
        if turn and _registration_error(
                seen, reference, registered, registered) \
                >= _registration_error(upright, reference, registered,
                                       registered):
            turn = 0.0
    if abs(zoom - 1) < 1e-9 and turn == 0.0:
        return None
    return _warp_matrix(shape, zoom, turn)


def apply_warp(grey: np.ndarray, warp: np.ndarray) -> np.ndarray:
    """``grey`` under ``warp``; what comes in from outside the frame is the
    background (the border's median)."""
    h, w = grey.shape
    return cv2.warpAffine(grey, warp, (w, h), flags=cv2.INTER_LINEAR,
                          borderMode=cv2.BORDER_CONSTANT,
                          borderValue=_border(grey))
