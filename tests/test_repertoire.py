"""The repertoire as data: Table 1's file, poses and primitives a scenario
adds, the walk over the pose graph, and the checks against the URDF."""

import pathlib
import subprocess
import sys
import textwrap
import unittest

import numpy as np

from mns_drake.diagram.senses import joint_layout
from mns_drake.pipeline.simulation import phase_schedule
from mns_drake.robot.actions import joint_segments
from mns_drake.robot.darwin_op import JOINT_INDEX, URDF_PATH, rest_pose
from mns_drake.robot.repertoire import (
    REST,
    Primitive,
    Repertoire,
    RepertoireError,
)
from mns_drake.robot.urdf import joint_limits
from mns_drake.scenario import ScenarioError, load_scenario
from mns_drake.scenario.repertoire import builtin_repertoire

ROOT = pathlib.Path(__file__).resolve().parents[1]

# Table 1's raises, with the pose each takes (right, left or both arms):
# the paper's primitives as the code built them before they were data.
_RAISED = {"RAR180": ("r", 0, 2.20), "LAR180": ("l", 0, 2.20),
           "BAR180": ("rl", 0, 2.20), "RAR90": ("r", 0, 0.785),
           "LAR90": ("l", 0, 0.785), "BAR90": ("rl", 0, 0.785),
           "RRAF": ("r", 3.05, None), "RLAF": ("l", 3.05, None),
           "RBAF": ("rl", 3.05, None), "RRAF90": ("r", np.pi / 2, None),
           "RLAF90": ("l", np.pi / 2, None),
           "RBAF90": ("rl", np.pi / 2, None)}


def _raised_pose(label, head_tilt):
    arms, pitch, roll = _RAISED[label]
    q = rest_pose(head_tilt)
    for side in arms:
        sign = 1.0 if side == "r" else -1.0
        if pitch:
            q[JOINT_INDEX[f"{side}_shoulder_pitch"]] = sign * pitch
        if roll is not None:
            q[JOINT_INDEX[f"{side}_shoulder_roll"]] = sign * roll
    return q


def _elbows(**extra):
    poses = {"r_sideways90": {"r_shoulder_roll": 0.785},
             "r_bent": {"r_shoulder_roll": 0.785, "r_elbow": -0.5}}
    primitives = {
        "RAR90": Primitive("RAR90", "raise", REST, "r_sideways90"),
        "RBE": Primitive("RBE", "bend", "r_sideways90", "r_bent"),
        "RUE": Primitive("RUE", "unbend", "r_bent", "r_sideways90"),
        "RAL90": Primitive("RAL90", "lower", "r_sideways90", REST)}
    primitives.update(extra)
    return poses, primitives


class TestTable1(unittest.TestCase):
    def test_the_file_gives_table_1_bit_for_bit(self):
        repertoire = builtin_repertoire().model()
        self.assertEqual(len(repertoire.labels), 24)
        for label in _RAISED:
            raised = _raised_pose(label, 0.66)
            a = repertoire.action(label, 0.66)
            self.assertEqual(a.q_start.tobytes(), rest_pose(0.66).tobytes())
            self.assertEqual(a.q_end.tobytes(), raised.tobytes(), label)
            # Its lower is the primitive back, and only one leaves there.
            lower, = repertoire.exits(repertoire.primitives[label].end)
            b = repertoire.action(lower, 0.66)
            self.assertEqual(b.q_start.tobytes(), raised.tobytes())
            self.assertEqual(b.q_end.tobytes(), rest_pose(0.66).tobytes())

    def test_the_walk_is_raise_lower_pairs_in_a_random_order(self):
        repertoire = builtin_repertoire().model()
        walk = repertoire.walk(repertoire.labels, 2,
                               np.random.default_rng(3))
        self.assertEqual(len(walk), 48)
        for raise_, lower in zip(walk[::2], walk[1::2]):
            self.assertEqual(repertoire.primitives[raise_].start, REST)
            self.assertEqual(repertoire.primitives[lower].start,
                             repertoire.primitives[raise_].end)
        other = repertoire.walk(repertoire.labels, 2,
                                np.random.default_rng(4))
        self.assertNotEqual(walk, other)
        self.assertEqual(sorted(walk), sorted(other))
        # A lower asked for brings its raise in.
        self.assertEqual(repertoire.walk(["RAL90"], 1,
                                         np.random.default_rng(0)),
                         ["RAR90", "RAL90"])


class TestWalk(unittest.TestCase):
    def test_each_primitive_starts_where_the_last_ended(self):
        repertoire = Repertoire(*_elbows())
        walk = repertoire.walk(["RAR90"], 4, np.random.default_rng(0))
        pose = REST
        for label in walk:
            self.assertEqual(repertoire.primitives[label].start, pose)
            pose = repertoire.primitives[label].end
        self.assertEqual(pose, REST)
        # The raised pose's exit performed least goes first: every
        # excursion bends and unbends the elbow before it lowers.
        self.assertEqual(walk, ["RAR90", "RBE", "RUE", "RAL90"] * 4)

    def test_moved_joints_are_the_arms_and_what_the_poses_change(self):
        poses, primitives = _elbows()
        poses["nod"] = {"head_tilt": 0.3}
        primitives["NOD"] = Primitive("NOD", "nod", REST, "nod")
        primitives["UNNOD"] = Primitive("UNNOD", "back", "nod", REST)
        moved = Repertoire(poses, primitives).moved_joints()
        self.assertIn(JOINT_INDEX["head_tilt"], moved)
        self.assertNotIn(JOINT_INDEX["r_knee"], moved)


class TestChecks(unittest.TestCase):
    def test_an_unknown_joint_or_pose(self):
        poses, primitives = _elbows()
        poses["r_bent"]["r_elbo"] = 0.1
        with self.assertRaisesRegex(RepertoireError,
                                    r"poses\.r_bent: unknown joint 'r_elbo'"):
            Repertoire(poses, primitives)
        poses, primitives = _elbows(X=Primitive("X", "", REST, "nowhere"))
        with self.assertRaisesRegex(RepertoireError,
                                    r"primitives\.X\.end: unknown pose"):
            Repertoire(poses, primitives)

    def test_a_primitive_no_walk_reaches_or_returns_from(self):
        poses, primitives = _elbows()
        poses["up"] = {"l_shoulder_roll": -0.785}
        primitives["LAL90"] = Primitive("LAL90", "", "up", REST)
        with self.assertRaisesRegex(RepertoireError,
                                    r"primitives\.LAL90: no walk from rest"):
            Repertoire(poses, primitives)
        poses, primitives = _elbows()
        del primitives["RAL90"]
        with self.assertRaisesRegex(RepertoireError,
                                    r"back to rest"):
            Repertoire(poses, primitives)

    def test_a_pose_beyond_a_joint_limit(self):
        lower, upper = joint_limits(URDF_PATH, list(JOINT_INDEX))
        builtin_repertoire().model().check_limits(lower, upper, 0.66)
        poses, primitives = _elbows()
        poses["r_bent"]["r_elbow"] = -4.0
        with self.assertRaisesRegex(RepertoireError,
                                    r"poses\.r_bent\.r_elbow: -4 is beyond"):
            Repertoire(poses, primitives).check_limits(lower, upper, 0.66)


class TestFullBody(unittest.TestCase):
    """``scenarios/full_body.yaml``: the elbows, the legs and the head."""

    @classmethod
    def setUpClass(cls):
        cls.scenario = load_scenario([ROOT / "scenarios/quick.yaml",
                                      ROOT / "scenarios/full_body.yaml"])
        cls.schedule = phase_schedule(cls.scenario, "babbling")

    def test_babbling_walks_the_head_elbows_and_legs(self):
        labels = [p.label for p in self.schedule.primitives]
        self.assertLessEqual({"RBE", "RUE", "LBE", "LUE", "RLL", "RLD",
                              "LLL", "LLD", "HND", "HNU", "HTL", "HTB"},
                             set(labels))
        repertoire = self.schedule.repertoire
        pose = REST
        for label in labels:
            self.assertEqual(repertoire.primitives[label].start, pose)
            pose = repertoire.primitives[label].end

    def test_f5_and_the_truth_read_the_joints_it_moves(self):
        moved = joint_layout(URDF_PATH, self.schedule.repertoire).arm
        for joint in ("r_knee", "l_hip_pitch", "head_tilt", "head_pan",
                      "r_elbow"):
            self.assertIn(JOINT_INDEX[joint], moved)
        # The commanded angles' truth finds the leg lifts and the nods.
        times = np.arange(0, self.schedule.end_time, 1 / 30)
        q = np.array([self.schedule.desired_state(t)[0] for t in times])
        found = [g.label for g in joint_segments(
            times, q, self.schedule, speed_threshold=0.1)]
        self.assertEqual(found, [p.label for p in self.schedule.primitives])


class TestScenarioRepertoire(unittest.TestCase):
    def test_a_scenario_adds_poses_and_primitives_to_table_1(self):
        scenario = load_scenario(overrides=textwrap.dedent("""
            repertoire:
              poses:
                r_bent: {r_shoulder_roll: 0.785, r_elbow: -0.5}
              primitives:
                RBE: {description: Right Elbow Bend, start: r_sideways90,
                      end: r_bent}
                RUE: {description: Right Elbow Unbend, start: r_bent,
                      end: r_sideways90, duration_range_s: [0.5, 0.8]}
            """))
        repertoire = scenario.repertoire.model()
        self.assertEqual(len(repertoire.labels), 26)
        self.assertEqual(repertoire.labels[-2:], ("RBE", "RUE"))
        self.assertEqual(repertoire.primitives["RUE"].duration_range_s,
                         (0.5, 0.8))

    def test_bad_repertoires_are_refused_in_one_line(self):
        for text, message in (
                ("{repertoire: {poses: {p: {r_elbo: 0.1}}}}", "r_elbo"),
                ("{repertoire: {primitives: {X: {start: rest, end: up}}}}",
                 "primitives.X.end': unknown pose 'up'"),
                ("{repertoire: {poses: {p: {r_elbow: -4.0}}, primitives: "
                 "{X: {start: rest, end: p}, Y: {start: p, end: rest}}}}",
                 "poses.p.r_elbow")):
            with self.assertRaises(ScenarioError) as caught:
                load_scenario(overrides=text)
            self.assertIn(message, str(caught.exception))
            self.assertNotIn("\n", str(caught.exception))

    def test_the_cli_exits_2_on_a_bad_repertoire(self):
        run = subprocess.run(
            [sys.executable, "-m", "mns_drake.cli", "run", "--set",
             "{repertoire: {primitives: {X: {start: rest, end: up}}}}",
             "--out", "/nonexistent/never"], capture_output=True, text=True)
        self.assertEqual(run.returncode, 2, run.stderr)
        self.assertIn("primitives.X.end", run.stderr)


if __name__ == "__main__":
    unittest.main()
