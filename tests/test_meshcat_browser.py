"""The Meshcat replay as a person sees it: recording.html loaded in a real
(headless) Chromium, its first picture taken, and the robots found in it.
The replay opens framed on the observer and its twin (not on an empty
floor with both robots a few pixels tall), with every perspective camera
drawn as a small labelled frustum that covers no robot, and the area
markers with their legend."""

import dataclasses
import os
import pathlib
import shutil
import subprocess
import tempfile
import unittest

import cv2
import numpy as np

from mns_drake.diagram.build import BuildMnsDiagram
from mns_drake.pipeline.simulation import (
    make_meshcat,
    phase_schedule,
    simulate,
)
from mns_drake.scenario import load_scenario

WIDTH, HEIGHT = 1280, 720
# Each robot is at least this share of the picture's height, the two
# together at least this share of its pixels.
ROBOT_HEIGHT_SHARE = 0.3
ROBOTS_AREA_SHARE = 0.02


def screenshot(html: pathlib.Path, png: pathlib.Path) -> np.ndarray:
    chromium = shutil.which("chromium")
    if chromium is None:
        raise AssertionError("Debian's chromium is not installed: run "
                             "bash scripts/setup.sh")
    # Its own profile, and no X display: the process's private Xvfb (set
    # by the renderer in DISPLAY) is not for the browser.
    env = {k: v for k, v in os.environ.items() if k != "DISPLAY"}
    # WebGL on ANGLE's SwiftShader (CPU). Chromium 156 no longer knows
    # --use-gl=swiftshader: with it the GPU process failed to start twice
    # and the page then hung in most runs (measured here: 5 of 8 hung past
    # 60 s alone, 5 s each and none hung with these flags, 11 s with both
    # cores busy).
    command = [
        chromium, "--headless=new", "--no-sandbox", "--use-gl=angle",
        "--use-angle=swiftshader", "--enable-unsafe-swiftshader",
        "--disable-dev-shm-usage",
        "--no-first-run", f"--window-size={WIDTH},{HEIGHT}",
        f"--user-data-dir={png.parent / 'profile'}",
        "--virtual-time-budget=8000", f"--screenshot={png}", html.as_uri()]
    # A hung browser is tried again, a failing one is not.
    for attempt in range(3):
        try:
            subprocess.run(command, capture_output=True, timeout=120,
                           check=True, env=env)
            break
        except subprocess.TimeoutExpired:
            if attempt == 2:
                raise
    return cv2.imread(str(png))


def robots(image: np.ndarray) -> list:
    """Bounding boxes (x, y, w, h, area) of the two largest things that
    stand out from the background, largest first. The background (a smooth
    gradient) is a wide median of the picture; thin lines (frustums, axes)
    are opened away."""
    small = cv2.resize(image, (WIDTH // 4, HEIGHT // 4),
                       interpolation=cv2.INTER_AREA)
    background = cv2.resize(cv2.medianBlur(small, 61), (WIDTH, HEIGHT))
    mask = np.abs(image.astype(int) - background.astype(int)).max(axis=2) > 30
    mask[:30] = False                   # Meshcat's "Open Controls" bar
    mask = cv2.morphologyEx(mask.astype(np.uint8), cv2.MORPH_OPEN,
                            np.ones((5, 5), np.uint8))
    _, _, stats, _ = cv2.connectedComponentsWithStats(mask)
    stats = sorted(stats[1:].tolist(), key=lambda s: -s[4])
    return stats[:2]


class TestReplayInABrowser(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.dir = pathlib.Path(tempfile.mkdtemp())
        scenario = load_scenario(overrides=(
            "{babbling: {actions: [RAR180], repetitions: 1}, "
            "viewpoint_variety: {azimuth_deg: 0.0, elevation_deg: 0.0}}"))
        # Every perspective trained, so that babbling stages them all, as
        # the recall does (one of them stands where the replay looks
        # from).
        scenario.perspectives = [dataclasses.replace(p, trained=True)
                                 for p in scenario.perspectives]
        cls.views = [p.name for p in scenario.perspectives]
        meshcat = make_meshcat()
        mns = BuildMnsDiagram(scenario=scenario,
                              schedule=phase_schedule(scenario, "babbling"),
                              phase="babbling", meshcat=meshcat)
        simulate(mns)
        cls.meshcat = meshcat
        cls.html = cls.dir / "recording.html"
        cls.html.write_text(meshcat.StaticHtml())
        cls.image = screenshot(cls.html, cls.dir / "replay.png")
        # The same picture with every camera's frustum and name plate, and
        # the legend, hidden.
        for view in cls.views:
            meshcat.SetProperty(f"/perspectives/{view}", "visible", False)
        meshcat.SetProperty("/mns_markers/legend", "visible", False)
        unlabelled = cls.dir / "unlabelled.html"
        unlabelled.write_text(meshcat.StaticHtml())
        cls.unlabelled = screenshot(unlabelled, cls.dir / "unlabelled.png")

    @classmethod
    def tearDownClass(cls):
        shutil.rmtree(cls.dir, ignore_errors=True)

    def test_the_robots_fill_the_picture(self):
        self.assertEqual(self.image.shape, (HEIGHT, WIDTH, 3))
        found = robots(self.image)
        self.assertEqual(len(found), 2)
        for _x, _y, _w, h, _area in found:
            self.assertGreaterEqual(h / HEIGHT, ROBOT_HEIGHT_SHARE,
                                    found)
        self.assertGreaterEqual(sum(s[4] for s in found) / (WIDTH * HEIGHT),
                                ROBOTS_AREA_SHARE, found)
        # The observer on the left half, its twin on the right.
        centres = sorted(x + w / 2 for x, _, w, _, _ in found)
        self.assertLess(centres[0], WIDTH / 2)
        self.assertGreater(centres[1], WIDTH / 2)

    def test_no_label_or_frustum_covers_a_robot(self):
        labels = np.abs(self.image.astype(int) - self.unlabelled.astype(
            int)).max(axis=2) > 40
        self.assertGreater(labels.sum(), 500)      # the cameras are seen
        found = robots(self.unlabelled)
        self.assertEqual(len(found), 2)
        for x, y, w, h, _area in found:
            self.assertEqual(labels[y:y + h, x:x + w].sum(), 0,
                             (x, y, w, h))

    def test_every_perspective_camera_is_a_labelled_frustum(self):
        for view in self.views:
            for part in ("frustum", "label"):
                self.assertTrue(self.meshcat.HasPath(
                    f"/perspectives/{view}/{part}"), (view, part))
        self.assertTrue(self.meshcat.HasPath("/mns_markers/legend"))


class TestStaging(unittest.TestCase):
    def test_labels_are_sent_and_their_files_removed(self):
        # The label meshes are written to a temporary folder that Meshcat
        # reads when they are set; nothing is left behind in /tmp.
        from pydrake.geometry import Meshcat
        from pydrake.math import RigidTransform

        from mns_drake.diagram.visualization import stage_scene

        meshcat = Meshcat()
        with tempfile.TemporaryDirectory() as private:
            before, tempfile.tempdir = tempfile.tempdir, private
            try:
                stage_scene(meshcat, observer_xyz=[0, 0, 0.3],
                            demonstrator_xyz=[0.8, 0, 0.3], perspectives={
                                "v1": RigidTransform([1.0, 1.0, 0.3]),
                                "v2": RigidTransform([1.0, -1.0, 0.3])},
                            fov_y_rad=0.8, aspect=4 / 3)
            finally:
                tempfile.tempdir = before
            self.assertEqual(os.listdir(private), [])
        html = meshcat.StaticHtml()
        for view in ("v1", "v2"):
            self.assertTrue(meshcat.HasPath(f"/perspectives/{view}/label"))
        # Each label's texture travels with the scene.
        self.assertGreaterEqual(html.count("image/png"), 2)


if __name__ == "__main__":
    unittest.main()
