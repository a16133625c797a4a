"""The action library, babbling schedules and the joint-based truth."""

import unittest

import numpy as np
from pydrake.math import RigidTransform
from pydrake.multibody.plant import MultibodyPlant

from mns_drake.robot.actions import (
    LABELS,
    LOWER_OF,
    RAISE_LABELS,
    joint_segments,
    make_action,
    make_schedule,
    min_jerk,
)
from mns_drake.robot.darwin_op import JOINT_NAMES, mirror_matrix
from mns_drake.robot.scene import AddDarwinOp

TABLE_1 = """RAR180 RBAF RAL180 LBAF LAR180 RLAF90 LAL180 LLAF90 BAR180 RRAF
BAL180 LRAF LAR90 RRAF90 LAL90 LRAF90 RAR90 RLAF RAL90 LLAF BAR90 RBAF90 BAL90
LBAF90""".split()


def joint_limits():
    plant = MultibodyPlant(0.0)
    robot = AddDarwinOp(plant, name="robot", X_WT=RigidTransform())
    plant.Finalize()
    lo = [plant.GetJointByName(n, robot).position_lower_limits()[0]
          for n in JOINT_NAMES]
    hi = [plant.GetJointByName(n, robot).position_upper_limits()[0]
          for n in JOINT_NAMES]
    return np.array(lo), np.array(hi)


def schedule(seed, **kwargs):
    args = dict(labels=LABELS, repetitions=2, duration_range_s=[1.0, 2.0],
                pause_range_s=[0.2, 0.6], fluid_probability=0.3)
    args.update(kwargs)
    return make_schedule(rng=np.random.default_rng(seed), **args)


class TestActions(unittest.TestCase):
    def test_all_24_labels_of_table_1(self):
        self.assertEqual(sorted(LABELS), sorted(TABLE_1))
        self.assertEqual(len(RAISE_LABELS), 12)

    def test_end_poses_within_limits_and_different_from_start(self):
        lo, hi = joint_limits()
        M = mirror_matrix()
        for label in LABELS:
            a = make_action(label)
            for q in (a.q_start, a.q_end, M @ a.q_start, M @ a.q_end):
                # Both the observer and its mirror twin can take the pose.
                self.assertTrue(np.all(q >= lo) and np.all(q <= hi), label)
            self.assertGreater(np.abs(a.q_end - a.q_start).max(), 1.0, label)

    def test_raise_and_lower_are_inverses(self):
        for raise_label, lower_label in LOWER_OF.items():
            up, down = make_action(raise_label), make_action(lower_label)
            np.testing.assert_array_equal(up.q_start, down.q_end)
            np.testing.assert_array_equal(up.q_end, down.q_start)

    def test_min_jerk_starts_and_ends_at_rest(self):
        phase, dphase = min_jerk(np.array([0.0, 0.5, 1.0]))
        np.testing.assert_allclose(phase, [0, 0.5, 1])
        np.testing.assert_allclose(dphase[[0, 2]], 0)

    def test_same_seed_same_schedule_and_other_seed_another(self):
        self.assertEqual(schedule(3).primitives, schedule(3).primitives)
        self.assertNotEqual(schedule(3).primitives, schedule(4).primitives)

    def test_schedule_is_raise_lower_pairs_repeated(self):
        s = schedule(5, repetitions=3)
        labels = [p.label for p in s.primitives]
        self.assertEqual(len(labels), 24 * 3)
        for up, down in zip(labels[::2], labels[1::2]):
            self.assertEqual(LOWER_OF[up], down)
        for label in LABELS:
            self.assertEqual(labels.count(label), 3)
        for a, b in zip(s.primitives, s.primitives[1:]):
            self.assertGreaterEqual(b.t0, a.t1 - 1e-12)
            self.assertTrue(1.0 <= a.duration <= 2.0)

    def test_commanded_trajectory_is_continuous(self):
        s = schedule(6)
        t = np.arange(0, s.end_time, 0.001)
        q = np.array([s.desired_state(ti)[0] for ti in t])
        self.assertLess(np.abs(np.diff(q, axis=0)).max(), 0.02)
        v = np.array([s.desired_state(ti)[1] for ti in t[:3000]])
        np.testing.assert_allclose(np.gradient(q[:3000], t[:3000], axis=0),
                                   v, atol=0.02)

    def test_joint_segments_of_the_commanded_motion(self):
        s = schedule(8, fluid_probability=0.0)
        t = np.arange(0, s.end_time, 1 / 30)
        q = np.array([s.desired_state(ti)[0] for ti in t])
        segments = joint_segments(t, q, s, speed_threshold=0.05)
        self.assertEqual([g.label for g in segments],
                         [p.label for p in s.primitives])
        for g, p in zip(segments, s.primitives):
            # The threshold only trims the faint ends of the profile.
            self.assertLessEqual(abs(t[g.start] - p.t0), 0.2)
            self.assertLessEqual(abs(t[g.end] - p.t1), 0.2)


if __name__ == "__main__":
    unittest.main()
