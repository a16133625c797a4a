"""`mns-drake run scenarios/quick.yaml --out X`, end to end."""

import base64
import contextlib
import dataclasses
import json
import os
import pathlib
import re
import shutil
import subprocess
import sys
import unittest
from unittest import mock

import cv2
import msgpack
import numpy as np

from mns_drake.persistence import load_model
from mns_drake.robot.actions import LOWER_OF, RAISE_OF
from mns_drake.robot.cameras import foreground_share
from mns_drake.scenario import ScenarioError, load_scenario

ROOT = pathlib.Path(__file__).resolve().parents[1]
OUT = ROOT / "tests" / "artifacts" / "quick_run"
RECALL_OUT = ROOT / "tests" / "artifacts" / "quick_recall"


def animation_tracks(html: str, track: str = ".position") -> dict:
    """Meshcat path -> values of one track (e.g. positions, frames x 3, or
    ".visible") of the replay's animation."""
    for blob in re.findall(r"data:application/octet-binary;base64,"
                           r"([A-Za-z0-9+/=]+)", html):
        command = msgpack.unpackb(base64.b64decode(blob),
                                  strict_map_key=False)
        if command.get("type") == "set_animation":
            tracks = {}
            for animation in command["animations"]:
                for t in animation["clip"]["tracks"]:
                    if t["name"] == track:
                        tracks[animation["path"]] = np.array(
                            [k["value"] for k in t["keys"]])
            return tracks
    return {}


@contextlib.contextmanager
def rendered_at(scenario):
    """Every scene built meanwhile renders its perspectives where
    ``scenario`` puts them, whatever the scenario it is built from says."""
    import mns_drake.diagram.senses
    import mns_drake.perception.routing
    real = mns_drake.diagram.senses.AddMirrorScene
    poses = {p.name: p for p in scenario.perspectives}

    def add(builder, *, perspectives, **kwargs):
        return real(builder, perspectives=[poses.get(p.name, p)
                                           for p in perspectives], **kwargs)
    with mock.patch.object(mns_drake.diagram.senses, "AddMirrorScene",
                           add), \
            mock.patch.object(mns_drake.perception.routing,
                              "AddMirrorScene", add):
        yield


class TestQuickRun(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        shutil.rmtree(OUT, ignore_errors=True)
        cls.result = subprocess.run(
            [sys.executable, "-m", "mns_drake.cli", "run",
             "scenarios/quick.yaml", "--out", str(OUT), "--workers", "2"],
            cwd=ROOT, capture_output=True, text=True, timeout=600)
        cls.scenario = load_scenario([ROOT / "scenarios/quick.yaml"])

    def test_exits_0(self):
        self.assertEqual(self.result.returncode, 0, self.result.stderr)

    def test_report(self):
        report = json.loads((OUT / "report.json").read_text())
        self.assertEqual(report["schema"], 1)
        self.assertEqual(report["seed"], 1)
        self.assertRegex(report["drake_version"], r"^1\.\d+")
        self.assertGreater(report["timing"]["sim_s"], 10)
        self.assertGreater(report["timing"]["wall_s"], 0)
        # Run over two workers: babbling and association in two shards
        # too (what they learn is tested against one process in
        # test_shards.py).
        timing = report["timing"]
        self.assertEqual(timing["babbling_shards"], 2)
        self.assertEqual(len(timing["babbling_shard_wall_s"]), 2)
        self.assertEqual(timing["association_shards"], 2)
        self.assertEqual(len(timing["association_shard_wall_s"]), 2)
        self.assertGreater(timing["association_replay_wall_s"], 0)
        babbling = report["babbling"]
        self.assertEqual(babbling["primitives"], 12)
        self.assertEqual(set(babbling["views"]), {"v0", "v1", "v2"})
        for view, stats in babbling["views"].items():
            self.assertGreater(stats["min_foreground_share"], 0.03, view)
        self.assertEqual(report["rejected_inputs"],
                         {"camera_frames": {"v0": 0, "v1": 0, "v2": 0},
                          "joint_frames": 0})

    def test_ground_truth_segments_follow_the_schedule(self):
        segments = json.loads((OUT / "segments.json").read_text())
        self.assertEqual([s["label"] for s in segments["ground_truth"]],
                         [p["label"] for p in segments["schedule"]])
        fps = segments["frame_rate_hz"]
        for truth, planned in zip(segments["ground_truth"],
                                  segments["schedule"]):
            self.assertLess(abs(truth["start"] / fps - planned["t0"]), 0.25)
            self.assertLess(abs(truth["end"] / fps - planned["t1"]), 0.25)

    def test_a_frame_per_camera(self):
        background = np.round(
            255 * np.array(self.scenario.camera.background.rgba[:3]))
        for view in ("v0", "v1", "v2"):
            image = cv2.imread(str(OUT / "frames" / f"{view}.png"))
            self.assertEqual(image.shape, (240, 320, 3), view)
            rgb = cv2.cvtColor(image, cv2.COLOR_BGR2RGB)
            self.assertGreater(foreground_share(rgb, background), 0.03, view)
        self.assertTrue((OUT / "frames" / "contact_sheet.png").is_file())

    def test_replay_shows_both_robots_moving(self):
        tracks = animation_tracks((OUT / "recording.html").read_text())
        for robot in ("observer", "twin"):
            for side in ("l", "r"):
                path = f"/drake/visualizer/{robot}/{side}_forearm"
                self.assertIn(path, tracks)
                travel = np.ptp(tracks[path], axis=0).max()
                self.assertGreater(travel, 0.1, path)

    def test_segmentation_of_the_rendered_video(self):
        """Boundary F1 within +/-3 frames against the joint-based truth:
        >= 0.95 from the self view, >= 0.85 from every other view."""
        seg = json.loads((OUT / "report.json").read_text())["segmentation"]
        self.assertEqual(set(seg["per_view"]), {"v0", "v1", "v2"})
        self.assertGreaterEqual(seg["per_view"]["v0"]["boundary_f1"], 0.95)
        for view in ("v1", "v2"):
            self.assertGreaterEqual(seg["per_view"][view]["boundary_f1"],
                                    0.85, view)
        for view, v in seg["per_view"].items():
            self.assertGreater(v["start_accuracy_pct"], 90, view)
            self.assertGreater(v["end_accuracy_pct"], 90, view)
        self.assertEqual(set(seg["per_action"]),
                         {"RAR90", "RAL90", "RRAF90", "LRAF90", "BAR180",
                          "BAL180"})
        self.assertIn("v1", seg["baseline_raw_difference"]["per_view"])
        for view in ("v0", "v1", "v2"):
            self.assertTrue((OUT / "figures" / f"significance_{view}.png")
                            .is_file())
        self.assertIn("| RAR90 |", (OUT / "report.md").read_text())

    def test_f5_motor_classes(self):
        """Repetitions share a class, primitives differ (purity, at most
        1.5x as many classes as actions), regeneration within 0.05 rad,
        and Fig 13: as vigilance falls, CR rises and the error grows."""
        f5 = json.loads((OUT / "report.json").read_text())["f5"]
        self.assertEqual(f5["segments_learned"], 12)
        self.assertGreaterEqual(f5["class_purity"], 0.95)
        self.assertLessEqual(f5["motor_classes"], 1.5 * f5["true_actions"])
        self.assertGreaterEqual(f5["motor_classes"], f5["true_actions"])
        self.assertLess(f5["regeneration_rms_rad"]["max"], 0.05)
        sweep = sorted(f5["vigilance_sweep"], key=lambda r: r["vigilance"])
        cr = [r["compression_ratio"] for r in sweep]
        err = [r["generalization_error"] for r in sweep]
        self.assertTrue(all(a > b for a, b in zip(cr, cr[1:])), cr)
        self.assertTrue(all(a > b for a, b in zip(err, err[1:])), err)
        for name in ("f5_vigilance.png", "f5_generated.png"):
            self.assertTrue((OUT / "figures" / name).is_file())

    def test_model_file_holds_what_was_learned(self):
        learned, scenario = load_model(OUT / "model.npz")
        self.assertEqual(set(learned["stsp"]), {"v0", "v1", "v2"})
        f5 = json.loads((OUT / "report.json").read_text())["f5"]
        self.assertEqual(len(learned["f5"].classes_), f5["motor_classes"])
        self.assertEqual(len(learned["f5_segments"]), f5["segments_learned"])
        self.assertIn("random_seed: 1", scenario)

    def test_block_diagram(self):
        # The whole, its scene, brain and logging a block each; then the
        # scene and the brain drawn alone.
        dot = (OUT / "diagram.dot").read_text()
        if shutil.which("dot"):
            for name in ("diagram", "diagram.scene", "diagram_recall.brain"):
                self.assertIn("<svg", (OUT / f"{name}.svg").read_text())
        for name in ("motor_babbling", "name=scene", "name=brain",
                     "name=logging", "v2.rgba_image", "f5.desired_state"):
            self.assertIn(name, dot)
        scene = (OUT / "diagram.scene.dot").read_text()
        for name in ("camera_v0", "camera_v2", "twin_mirror"):
            self.assertIn(name, scene)
        self.assertIn("partner_mirror",
                      (OUT / "diagram_recall.scene.dot").read_text())
        self.assertIn("noise_v0_sp20",
                      (OUT / "diagram_recall.scene.dot").read_text())
        recall = (OUT / "diagram_recall.brain.dot").read_text()
        for name in ("stsp_v3", "stsp_v0_sp20_median3", "name=pf",
                     "name=stsa", "name=aip", "name=f5"):
            self.assertIn(name, recall)
        self.assertNotIn("camera_v3", recall)

    def test_recall(self):
        """Table 2 on the quick scenario: 100 % from the self view, all but
        one of 6 from the other trained views and no wrong answer (v2, 180
        degrees, fails BAL180: its own classes fail it and, on body parts,
        so does its view-tolerant fallback, which on frames recalled it;
        measured, 6 of 6 with scenarios/ablation_tolerant_images.yaml; v1
        fails BAR180, its own right class refused by the check through
        the part detector, docs/view_invariance.md section 5); the view
        never trained gets an answer or an explicit failure for every
        primitive; a raise is never recalled as its lower nor the
        reverse."""
        report = json.loads((OUT / "report.json").read_text())
        per_view = report["recall"]["per_view"]
        self.assertEqual(set(per_view), {"v0", "v1", "v2", "v3"})
        self.assertEqual(per_view["v0"]["trials"], 6)
        self.assertEqual(per_view["v0"]["recall_rate_pct"], 100.0)
        for view in ("v1", "v2"):
            self.assertTrue(per_view[view]["trained"])
            self.assertGreaterEqual(per_view[view]["correct"],
                                    per_view[view]["trials"] - 1, view)
            self.assertEqual(per_view[view]["wrong"], 0, view)
        untrained = per_view["v3"]
        self.assertFalse(untrained["trained"])
        self.assertEqual(untrained["trials"], 6)
        self.assertEqual(untrained["recalls"], 6)
        for true, row in report["recall"]["confusion"].items():
            for recalled in row:
                self.assertNotIn(recalled, (LOWER_OF.get(true),
                                            RAISE_OF.get(true)), true)
        # Over the trained views' 18 primitives, at most the two above;
        # v1's is the check's: without it v1 recalls all 6.
        self.assertGreaterEqual(report["recall"]["overall_pct"],
                                100.0 * 16 / 18 - 1e-9)
        from mns_drake.pipeline.replay import replay_recall
        unchecked = replay_recall(OUT, overrides=(
            "{stsa: {own_view_tolerant_end_vigilance: 0}}"))["per_view"]
        self.assertEqual(unchecked["v1"]["correct"], 6)
        self.assertEqual(unchecked["v1"]["wrong"], 0)

    def test_noise_early_recognition_and_imitation(self):
        report = json.loads((OUT / "report.json").read_text())
        noise = {(r["salt_pepper"], r["denoise"]): r["recall_rate_pct"]
                 for r in report["noise"]}
        densities = self.scenario.recall.salt_pepper
        self.assertEqual(set(noise), {(d, f) for d in densities
                                      for f in (False, True)})
        self.assertEqual(noise[(0.0, False)], 100.0)
        # Denoised, a noisy stream cut by its own STSp is recalled at
        # density 0.2, and its segments are the true ones.
        self.assertGreaterEqual(noise[(0.2, True)], 95.0)
        self.assertGreater(noise[(0.2, True)], noise[(0.2, False)])
        rows = {(r["salt_pepper"], r["denoise"]): r for r in report["noise"]}
        denoised = rows[0.2, True]
        self.assertEqual(denoised["stream"], "v0_sp20_median3")
        self.assertGreaterEqual(denoised["segmentation"]["boundary_f1"], 0.9)
        self.assertGreaterEqual(denoised["clean_segments_recall_pct"], 95.0)
        # Raw, it never stops changing enough to be cut right.
        self.assertLess(rows[0.2, False]["segmentation"]["boundary_f1"],
                        0.5)
        # Early recognition: one fraction per primitive the self view
        # recalled right, and most are recognised long before they end (a
        # prefix resonates with its own class first: partial recall).
        early = report["early_recognition"]["fractions"]
        self.assertEqual(len(early),
                         report["recall"]["per_view"]["v0"]["correct"])
        self.assertTrue(all(0.1 - 1e-9 <= f <= 1.0 for f in early))
        self.assertLess(float(np.median(early)), 0.5)
        self.assertAlmostEqual(report["early_recognition_fraction"],
                               float(np.mean(early)))
        imitation = report["imitation"]
        self.assertEqual(len(imitation["primitives"]), 6)
        for m in imitation["primitives"]:
            self.assertEqual(m["played"], m["label"])
        self.assertLess(imitation["joint_rmse_rad"], 0.1)
        for name in ("recall_noise.png", "early_recognition.png"):
            self.assertTrue((OUT / "figures" / name).is_file())
        self.assertTrue((OUT / "recording_recall.html").is_file())

    def test_replays_mark_segment_state_and_recalled_class(self):
        babbling = animation_tracks((OUT / "recording.html").read_text(),
                                    ".visible")
        active = babbling["/mns_markers/segment/active"]
        self.assertEqual(set(active.tolist()), {True, False})
        # A rising edge per primitive the self view found (and per run too
        # short to keep).
        rises = int(np.sum(np.diff(active.astype(int)) == 1))
        self.assertGreaterEqual(rises, 12)
        self.assertLessEqual(rises, 16)
        recall = animation_tracks(
            (OUT / "recording_recall.html").read_text(), ".visible")
        shown = [path for path, values in recall.items()
                 if "/recalled/class_" in path and values.any()]
        self.assertEqual(len(shown), 6)

    def test_signals_and_plot(self):
        from mns_drake.outputs.signals import load_signals
        signals, truth, fps = load_signals(OUT / "signals.npz")
        self.assertEqual(set(signals), {"babbling", "association",
                                        "recall"})
        t, zeta = signals["babbling"]["stsp_v0.significance_ratio"]
        self.assertEqual(len(t), len(zeta))
        self.assertEqual(len(truth["babbling"]), 12)
        t, nodes = signals["babbling"]["f5.node_count"]
        self.assertEqual(nodes[-1, 0], json.loads(
            (OUT / "report.json").read_text())["f5"]["nodes"])
        self.assertIn("stsa.recall_v3", signals["recall"])
        png = OUT / "figures" / "plot_test.png"
        result = subprocess.run(
            [sys.executable, "-m", "mns_drake.cli", "plot", str(OUT),
             "stsp_v0.significance_ratio", "f5.node_count", "--out",
             str(png)], cwd=ROOT, capture_output=True, text=True)
        self.assertEqual(result.returncode, 0, result.stderr)
        self.assertGreater(png.stat().st_size, 10000)
        result = subprocess.run(
            [sys.executable, "-m", "mns_drake.cli", "plot", str(OUT),
             "f5.nothing"], cwd=ROOT, capture_output=True, text=True)
        self.assertEqual(result.returncode, 2)
        self.assertIn("no signal 'f5.nothing'", result.stderr)
        self.assertEqual(result.stderr.strip().count("\n"), 0)

    def test_plots_name_components_and_classes(self):
        """A recall vector's components are named by its fields, a motor
        class by its action, and F5's executed class in the recall phase
        is the class PF recalled while its primitive plays."""
        from mns_drake.outputs.signals import (
            class_changes,
            component_names,
            load_signals,
            motor_class_component,
            run_class_names,
        )
        signals, _, fps = load_signals(OUT / "signals.npz")
        recall = signals["recall"]
        self.assertEqual(component_names("aip.recall_v1", 6),
                         ["count", "response", "confidence", "failed",
                          "first", "last"])
        self.assertEqual(component_names("stsp_v0.slow_features", 3),
                         ["[0]", "[1]", "[2]"])
        self.assertEqual(motor_class_component(
            "aip.recall_v1", component_names("aip.recall_v1", 6)), 1)
        self.assertIsNone(motor_class_component(
            "stsa.recall_v1", component_names("stsa.recall_v1", 6)))
        names = run_class_names(OUT)
        report = json.loads((OUT / "report.json").read_text())
        self.assertEqual(names, {int(c): n for c, n in
                                 report["f5"]["class_names"].items()})
        t, executed = recall["f5.executed_class"]
        played = class_changes(t, executed[:, 0], names)
        self.assertGreater(len(played), 0)
        # Each class played is one PF recalled (its response) before it.
        t_pf, pf = recall["pf.recall_v0"]
        for time, c, label in played:
            self.assertEqual(label, names[c])
            before = pf[t_pf <= time]
            self.assertIn(c, set(before[:, 1].astype(int)), (time, label))
        # And nothing plays before the first recall.
        first = t_pf[np.argmax(pf[:, 0] > 0)]
        self.assertTrue(np.all(executed[t < first, 0] == -1))

    def test_body_parts_from_depth(self):
        """The quick model's part detectors find the partner's parts
        within a few pixels of the label image on the trained cameras and
        (tests/test_build.py: the recall diagram reads no label image)."""
        report = json.loads((OUT / "report.json").read_text())
        rows = report["body_part_detector"]["per_view"]
        self.assertEqual(set(rows), {"v1", "v2", "v3"})
        for view in ("v1", "v2"):
            self.assertEqual(rows[view]["found_pct"], 100.0, view)
            self.assertLess(rows[view]["mean_centroid_error_px"], 3.0, view)
        # v3 lies 45 degrees from both: outside either detector's sector.
        self.assertGreater(rows["v3"]["mean_centroid_error_px"],
                           rows["v1"]["mean_centroid_error_px"])
        self.assertIn("## Body parts from depth",
                      (OUT / "report.md").read_text())
        # The brain reads each perspective's depth image.
        self.assertIn(">v1.depth_image<",
                      (OUT / "diagram_recall.dot").read_text())

    def test_routes_from_pixels_alone(self):
        """Every perspective is routed by its part detectors' vote shares
        (the trained cameras to themselves), and the router reads the
        images alone: cameras 15 degrees from each trained one, declared
        at each other's pose, go to the right channel by pixels and to the
        wrong one with the lever off (``recall.routing: declared``)."""
        from mns_drake.perception.routing import detector_channels, view_routes
        from mns_drake.pipeline.saved_model import load_learned
        from mns_drake.pipeline.simulation import phase_schedule
        rows = json.loads((OUT / "report.json").read_text())[
            "recall"]["per_view"]
        for view in ("v1", "v2", "v3"):
            self.assertEqual(rows[view]["routed_by"], "pixels", view)
        for view in ("v1", "v2"):
            self.assertEqual(rows[view]["seen_through"], view)
            shares = rows[view]["vote_shares"]
            self.assertEqual(set(shares), {"v1", "v2"})
            self.assertEqual(max(shares, key=shares.get), view)
        learned, _, yaml_text = load_learned(OUT / "model.npz")
        self.assertEqual(set(detector_channels(learned)), {"v1", "v2"})
        truth = load_scenario(base=("model", yaml_text), overrides=(
            "{perspectives: [{name: v1, azimuth_deg: 90.0}, {name: v2, "
            "azimuth_deg: 180.0}, {name: u1, azimuth_deg: 105.0, "
            "trained: false}, {name: u2, azimuth_deg: 165.0, "
            "trained: false}]}"))
        lie = load_scenario(base=("model", yaml_text), overrides=(
            "{perspectives: [{name: v1, azimuth_deg: 90.0}, {name: v2, "
            "azimuth_deg: 180.0}, {name: u1, azimuth_deg: 165.0, "
            "trained: false}, {name: u2, azimuth_deg: 105.0, "
            "trained: false}]}"))
        schedule = phase_schedule(truth, "recall")
        with rendered_at(truth):
            routes = view_routes(lie, learned, schedule, ["u1", "u2"])
            self.assertEqual({v: r.channel for v, r in routes.items()},
                             {"u1": "v1", "u2": "v2"})
            off = dataclasses.replace(lie, recall=dataclasses.replace(
                lie.recall, routing="declared"))
            routes = view_routes(off, learned, schedule, ["u1", "u2"])
            self.assertEqual({v: r.channel for v, r in routes.items()},
                             {"u1": "v2", "u2": "v1"})
            self.assertEqual({r.by for r in routes.values()}, {"declared"})

    def test_behaviours_are_learned_watched_and_named(self):
        """The partner shows two behaviours, then performs them and a
        chain that is no behaviour, fluidly: the brain's behaviour level
        learns each from the teacher's naming, the trained perspectives
        name both and reject the chain, no view names one wrong, the
        self view's imitation of a behaviour is close, and the replay
        shows the names."""
        from mns_drake.outputs.signals import load_signals
        from mns_drake.pipeline.experiment import recall_only
        from mns_drake.pipeline.simulation import make_meshcat
        out = ROOT / "tests" / "artifacts" / "quick_behaviours"
        shutil.rmtree(out, ignore_errors=True)
        _, yaml_text = load_model(OUT / "model.npz")
        scenario = load_scenario(
            [ROOT / "tests/scenarios/quick_behaviours.yaml"],
            base=("model", yaml_text))
        report = recall_only(model_path=OUT / "model.npz",
                             scenario=scenario, out_dir=out, workers=2,
                             meshcat=make_meshcat())
        behaviours = report["behaviours"]
        self.assertEqual(behaviours["learned"], ["flap", "salute"])
        # What the report scores is what the block said, logged.
        signals, _, _ = load_signals(out / "signals.npz")
        _, said = signals["recall"]["behaviours.behaviour_v1"]
        v1 = behaviours["per_view"]["v1"]["chains"]
        ended = {int(count): (int(first), int(b)) for count, first, _, b, _
                 in said if count > 0}
        self.assertGreaterEqual(len(ended), len(v1) - 1)
        names = scenario.recall.behaviours.names
        for count, (first, b) in ended.items():
            chain = v1[count - 1]
            self.assertEqual(first, chain["first"])
            self.assertEqual(names[b] if b >= 0 else None, chain["named"])
        # The replay names a behaviour the self view recognised.
        tracks = animation_tracks(
            (out / "recording_recall.html").read_text(), ".visible")
        named = {p for p, v in tracks.items()
                 if "/behaviour/named_" in p and v.any()}
        self.assertTrue(named, sorted(tracks))
        rows = behaviours["per_view"]
        self.assertEqual(set(rows), {"v0", "v1", "v2", "v3"})
        for view in ("v1", "v2"):
            row = rows[view]
            self.assertEqual((row["trials"], row["correct"]), (2, 2), view)
            self.assertEqual(row["unknown_rejected"], 1, view)
        for view, row in rows.items():
            self.assertEqual(row["wrong"], 0, view)
        # F5 imitates each behaviour named as one movement, not each
        # primitive.
        imitated = behaviours["imitation"]["behaviours"]
        self.assertTrue(imitated)
        self.assertEqual(report["imitation"]["primitives"], [])
        self.assertLess(behaviours["imitation"]["max_rmse_rad"], 0.05)
        self.assertIn("## Behaviours", (out / "report.md").read_text())

    def test_recall_reads_no_declared_pose(self):
        """The recall with the untrained view's declared pose withheld from
        everything but the renderer (the scenario says v3 is elsewhere; the
        cameras render where it is) gives the run's report: routing, the
        recall tests and everything after read no declared pose."""
        from mns_drake.pipeline.experiment import recall_only
        out = ROOT / "tests" / "artifacts" / "quick_recall_posed_elsewhere"
        shutil.rmtree(out, ignore_errors=True)
        _, yaml_text = load_model(OUT / "model.npz")
        truth = load_scenario(base=("model", yaml_text))
        elsewhere = load_scenario(base=("model", yaml_text), overrides=(
            "{perspectives: [{name: v1, azimuth_deg: 90.0}, {name: v2, "
            "azimuth_deg: 180.0}, {name: v3, azimuth_deg: 170.0, "
            "elevation_deg: 40.0, distance_m: 1.1, roll_deg: 20.0, "
            "trained: false}]}"))
        with rendered_at(truth):
            again = recall_only(model_path=OUT / "model.npz",
                                scenario=elsewhere, out_dir=out)
        run = json.loads((OUT / "report.json").read_text())

        def posed(value):
            # The report less its diagnostic of the declared pose.
            if isinstance(value, dict):
                return {k: posed(v) for k, v in value.items()
                        if k != "nearest_by_geometry"}
            return [posed(v) for v in value] if isinstance(
                value, list) else value
        # v3 is as near v1 as v2 (135 degrees): the first is named.
        self.assertEqual(run["recall"]["per_view"]["v3"][
            "nearest_by_geometry"], "v1")
        self.assertEqual(again["recall"]["per_view"]["v3"][
            "nearest_by_geometry"], "v2")
        for key in ("recall", "noise", "imitation", "body_part_detector"):
            self.assertEqual(posed(json.loads(json.dumps(again[key]))),
                             posed(run[key]), key)

    def test_a_killed_run_leaves_the_last_finished_one_whole(self):
        """A run killed midway into a folder that holds a finished run
        leaves that run as it was (its files unchanged, nothing of the new
        one mixed in), the new one's partial folder beside it."""
        import hashlib
        import signal
        import time
        folder = ROOT / "tests" / "artifacts" / "quick_run_killed"
        shutil.rmtree(folder, ignore_errors=True)
        for stale in folder.parent.glob(f".{folder.name}.partial-*"):
            shutil.rmtree(stale)
        shutil.copytree(OUT, folder)

        def digests():
            return {p.relative_to(folder).as_posix(): hashlib.sha256(
                p.read_bytes()).hexdigest()
                for p in folder.rglob("*") if p.is_file()}
        before = digests()
        run = subprocess.Popen(
            [sys.executable, "-m", "mns_drake.cli", "run",
             "scenarios/quick.yaml", "--set", "{random_seed: 3}", "--out",
             str(folder), "--workers", "1", "--quiet"], cwd=ROOT,
            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
            start_new_session=True)
        # Killed once it has written into its partial folder.
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline and not any(
                p.is_file() for p in folder.parent.glob(
                    f".{folder.name}.partial-*/*")):
            time.sleep(0.5)
        os.killpg(run.pid, signal.SIGKILL)
        run.wait()
        partial = list(folder.parent.glob(f".{folder.name}.partial-*"))
        self.assertEqual(len(partial), 1)
        self.assertEqual(digests(), before)
        shutil.rmtree(partial[0])

    def test_recall_command_reproduces_the_run(self):
        """``mns-drake recall`` on the saved model, in one process, gives
        the run's recall, which was sharded over two workers: every field
        of the report but the timing and every logged signal are the same
        (so saving and loading lose nothing, and neither does sharding)."""
        shutil.rmtree(RECALL_OUT, ignore_errors=True)
        result = subprocess.run(
            [sys.executable, "-m", "mns_drake.cli", "recall", "--model",
             str(OUT / "model.npz"), "--out", str(RECALL_OUT), "--quiet",
             "--workers", "1"],
            cwd=ROOT, capture_output=True, text=True, timeout=600)
        self.assertEqual(result.returncode, 0, result.stderr)
        run = json.loads((OUT / "report.json").read_text())
        again = json.loads((RECALL_OUT / "report.json").read_text())
        self.assertEqual(run["timing"]["recall_shards"], 2)
        self.assertEqual(again["timing"]["recall_shards"], 1)
        for key in ("recall", "noise", "early_recognition_fraction",
                    "early_recognition", "imitation", "true_primitives",
                    "body_part_detector"):
            self.assertEqual(again[key], run[key], key)
        with np.load(OUT / "signals.npz") as a, \
                np.load(RECALL_OUT / "signals.npz") as b:
            names = [k for k in a.files if k.startswith("recall/")]
            self.assertEqual(names, [k for k in b.files
                                     if k.startswith("recall/")])
            self.assertIn("recall/stsp_v2.slow_features/x", names)
            for name in names:
                np.testing.assert_array_equal(a[name], b[name], name)
        self.assertIn("/drake/visualizer/partner/r_forearm", animation_tracks(
            (OUT / "recording_recall.html").read_text()))
        # The recall folder holds no model; its report names the run's,
        # by path and digest, and the replay finds it there.
        self.assertEqual(again["model_sha256"], run["model_sha256"])
        from mns_drake.pipeline.replay import replay_recall
        replayed = replay_recall(RECALL_OUT)["per_view"]
        self.assertEqual(set(replayed), {"v0", "v1", "v2", "v3"})
        for view, row in replayed.items():
            self.assertEqual(row, run["recall"]["per_view"][view], view)
        table = subprocess.run(
            [sys.executable, "-m", "mns_drake.cli", "compare", str(OUT),
             str(RECALL_OUT)], cwd=ROOT, capture_output=True, text=True)
        self.assertEqual(table.returncode, 0, table.stderr)
        self.assertIn("| recall %, v0 | 100.0 | 100.0 |", table.stdout)

    def test_replay_decides_the_recall_again(self):
        """``mns-drake replay`` on the run's logged streams and its model:
        with the run's scenario, every view's recall row is the report's
        (the self view's PF's) and so is every noisy copy's recall rate,
        and every recall's confidence the one PF or STSa logged (so it
        reads the frames the recall read); stricter tests recall less (own
        camera's on the trained views, PF's path on the self view); a
        field other than pf's and stsa's is refused."""
        from mns_drake.pipeline.replay import replay_recall
        result = replay_recall(OUT)
        report = json.loads((OUT / "report.json").read_text())
        self.assertEqual(set(result["per_view"]), {"v0", "v1", "v2", "v3"})
        for view, row in result["per_view"].items():
            self.assertEqual(row, report["recall"]["per_view"][view], view)
        noise = {row["stream"]: row for row in report["noise"]}
        self.assertEqual(len(result["noise"]), len(noise) - 1)
        for row in result["noise"]:
            for key in ("recall_rate_pct", "clean_segments_recall_pct"):
                self.assertEqual(row[key], noise[row["stream"]][key],
                                 (row["stream"], key))
        # Not a copy of the report: the noisy copies recall differently.
        self.assertGreater(len({row["recall_rate_pct"]
                                for row in result["noise"]}), 1)
        with np.load(OUT / "signals.npz") as signals:
            for view, recalls in result["recalls"].items():
                area = "pf" if view == "v0" else "stsa"
                logged = signals[f"recall/{area}.recall_{view}/x"]
                confidence = {int(n): c for n, c in logged[:, :3:2]}
                self.assertEqual(len(recalls), int(logged[-1, 0]), view)
                for i, r in enumerate(recalls):
                    self.assertEqual(r["confidence"], confidence[i + 1],
                                     (view, i))
        strict = replay_recall(OUT, overrides=(
            "{stsa: {own_view_end_vigilance: 0.9999, "
            "own_view_loose_end_vigilance: 0}}"))["per_view"]
        for view in ("v1", "v2"):
            self.assertLess(strict[view]["correct"],
                            result["per_view"][view]["correct"] / 2, view)
        self.assertEqual(strict["v0"], result["per_view"]["v0"])
        strict_pf = replay_recall(OUT, overrides=(
            "{pf: {path_vigilance: 0.9999}}"))["per_view"]
        self.assertLess(strict_pf["v0"]["correct"],
                        result["per_view"]["v0"]["correct"] / 2)
        self.assertEqual(strict_pf["v1"], result["per_view"]["v1"])
        # recall_match is a recall setting: the replay's holds (no
        # resonance reaches 0.999); what the classes learned with is the
        # model's, and another value is refused, naming the field.
        unmatched = replay_recall(OUT, overrides=(
            "{stsa: {recall_match: 0.999}}"))["per_view"]
        self.assertEqual(sum(r["correct"] for v, r in unmatched.items()
                             if v != "v0"), 0)
        self.assertGreater(sum(r["correct"] for v, r in
                               result["per_view"].items() if v != "v0"), 0)
        self.assertEqual(unmatched["v0"], result["per_view"]["v0"])
        for text, field in (("{stsa: {vigilance: 0.8}}", "stsa.vigilance"),
                            ("{stsa: {vigilance_features: 16}}",
                             "stsa.vigilance_features")):
            with self.assertRaisesRegex(ScenarioError,
                                        f"^{field}: .* is not the model's"):
                replay_recall(OUT, overrides=text)
        out = ROOT / "tests" / "artifacts" / "quick_replay.json"
        out.unlink(missing_ok=True)
        cli = subprocess.run(
            [sys.executable, "-m", "mns_drake.cli", "replay", str(OUT),
             "--out", str(out)], cwd=ROOT, capture_output=True, text=True)
        self.assertEqual(cli.returncode, 0, cli.stderr)
        self.assertIn("| v1 | yes |", cli.stdout)
        self.assertEqual(json.loads(out.read_text())["per_view"],
                         result["per_view"])
        refused = subprocess.run(
            [sys.executable, "-m", "mns_drake.cli", "replay", str(OUT),
             "--set", "{camera: {fps: 20}}", "--out", str(out) + ".x"],
            cwd=ROOT, capture_output=True, text=True)
        self.assertEqual(refused.returncode, 2)
        self.assertIn("camera: differs from the run's scenario",
                      refused.stderr)
        self.assertEqual(refused.stderr.strip().count("\n"), 0)
        self.assertFalse(pathlib.Path(str(out) + ".x").exists())
        # Another model's classes would read the logged features wrongly.
        other = ROOT / "tests" / "artifacts" / "quick_other_model.npz"
        other.write_bytes((OUT / "model.npz").read_bytes() + b"\0")
        refused = subprocess.run(
            [sys.executable, "-m", "mns_drake.cli", "replay", str(OUT),
             "--model", str(other)], cwd=ROOT, capture_output=True,
            text=True)
        self.assertEqual(refused.returncode, 2, refused.stderr)
        self.assertIn("is not the model the run recalled with",
                      refused.stderr)
        self.assertEqual(refused.stderr.strip().count("\n"), 0)

    def test_recall_refuses_what_the_model_fixed_otherwise(self):
        """``mns-drake recall`` on a saved model refuses, up front and in
        one line, a scenario whose slow features or memory settings are
        not what the model learned with; nothing is written."""
        out = ROOT / "tests" / "artifacts" / "quick_recall_refused"
        shutil.rmtree(out, ignore_errors=True)
        for text, field in (
                ("{stsp: {n_components: 24}}", "stsp.n_components"),
                ("{viewpoint_variety: {n_components: 8}}",
                 "viewpoint_variety.n_components"),
                ("{stsp: {segmentation_components: 8}}",
                 "stsp.segmentation_components"),
                ("{viewpoint_variety: {tolerant_input: image}}",
                 "viewpoint_variety.tolerant_input"),
                ("{pf: {initial_covariance: 3.0}}", "pf.initial_covariance")):
            refused = subprocess.run(
                [sys.executable, "-m", "mns_drake.cli", "recall", "--model",
                 str(OUT / "model.npz"), "--set", text, "--out", str(out)],
                cwd=ROOT, capture_output=True, text=True)
            self.assertEqual(refused.returncode, 2, refused.stderr)
            self.assertIn(f"error: {field}: ", refused.stderr)
            self.assertIn("is not the model's", refused.stderr)
            self.assertEqual(refused.stderr.strip().count("\n"), 0)
            self.assertFalse(out.exists())

    def test_recall_without_stsa_reports_only_the_self_view(self):
        """With STSa switched off only PF recalls: the other views have no
        row, are listed as not recalled and stay out of every mean (no
        made-up 0 % rows counted as trained)."""
        out = ROOT / "tests" / "artifacts" / "quick_recall_no_stsa"
        shutil.rmtree(out, ignore_errors=True)
        result = subprocess.run(
            [sys.executable, "-m", "mns_drake.cli", "recall", "--model",
             str(OUT / "model.npz"), "--set", "{stsa: {enabled: false}}",
             "--out", str(out), "--quiet"],
            cwd=ROOT, capture_output=True, text=True, timeout=600)
        self.assertEqual(result.returncode, 0, result.stderr)
        recall = json.loads((out / "report.json").read_text())["recall"]
        self.assertEqual(list(recall["per_view"]), ["v0"])
        self.assertEqual(recall["not_recalled"], ["v1", "v2", "v3"])
        self.assertEqual(recall["overall_pct"],
                         recall["per_view"]["v0"]["recall_rate_pct"])
        self.assertIsNone(recall["never_trained"])
        self.assertIn("Not recalled (STSa disabled", (out / "report.md")
                      .read_text())


if __name__ == "__main__":
    unittest.main()
