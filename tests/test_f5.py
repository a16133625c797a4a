"""The F5 LeafSystem: learns the primitives STSp reports, in its context."""

import unittest

import numpy as np
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder, LeafSystem

from mns_drake.areas.events import MotorSequence, pack, size
from mns_drake.areas.f5 import F5
from mns_drake.diagram.build import joint_layout
from mns_drake.outputs.scoring.metrics import aligned_rms
from mns_drake.robot.actions import make_action, min_jerk
from mns_drake.robot.darwin_op import (
    ARM_INDICES,
    JOINT_NAMES,
    NUM_JOINTS,
    URDF_PATH,
)
from mns_drake.robot.repertoire import MAX_BEHAVIOUR_PRIMITIVES
from mns_drake.scenario import F5Config

FPS = 30.0
JOINTS = joint_layout(URDF_PATH)
# Frames of each primitive: RAR180 then its lower, then RAR180 again.
PLAN = [("RAR180", 10, 50), ("RAL180", 70, 105), ("RAR180", 130, 160)]


def joint_angles(frame):
    q = make_action("RAR180").q_start.copy()
    for label, first, last in PLAN:
        a = make_action(label)
        if frame >= first:
            s, _ = min_jerk(np.array((frame - first) / (last - first)))
            q = a.q_start + s * (a.q_end - a.q_start)
    return q


class Demonstrator(LeafSystem):
    """Feeds F5 the joint angles and the segments STSp would report (each
    known a few frames after it ended)."""

    def __init__(self, bad=()):
        super().__init__()
        self._bad = set(bad)
        self.DeclareVectorOutputPort("q", NUM_JOINTS, self._q)
        self.DeclareVectorOutputPort("segment", 3, self._segment)

    @staticmethod
    def frame(context):
        return int(round(context.get_time() * FPS))

    def _q(self, context, output):
        q = joint_angles(self.frame(context))
        if self.frame(context) in self._bad:
            q[2] = np.nan if self.frame(context) % 2 else 40.0
        if self.frame(context) in self._bad and self.frame(context) > 100:
            # Within 3.2 rad, but beyond head_tilt's own limit (0.94).
            q[2] = joint_angles(self.frame(context))[2]
            q[JOINT_NAMES.index("head_tilt")] = 1.5
        output.SetFromVector(q)

    def _segment(self, context, output):
        done = [(a, b) for _, a, b in PLAN if b + 4 <= self.frame(context)]
        output.SetFromVector([len(done), *(done[-1] if done else (-1, -1))])


class TestF5(unittest.TestCase):
    def setUp(self, bad=()):
        builder = DiagramBuilder()
        source = builder.AddSystem(Demonstrator(bad))
        self.f5 = builder.AddSystem(F5(F5Config(covariance_floor=1e-3),
                                       joints=JOINTS, period=1 / FPS))
        builder.Connect(source.GetOutputPort("q"),
                        self.f5.GetInputPort("q_sensed"))
        builder.Connect(source.GetOutputPort("segment"),
                        self.f5.GetInputPort("segment"))
        self.diagram = builder.Build()

    def test_learns_each_reported_primitive(self):
        simulator = Simulator(self.diagram)
        simulator.AdvanceTo(170 / FPS)
        context = self.f5.GetMyContextFromRoot(simulator.get_context())
        state = self.f5.state(context)
        self.assertEqual([(a, b) for a, b, _ in state.learned],
                         [(a, b) for _, a, b in PLAN])
        classes = [c for _, _, c in state.learned]
        self.assertEqual(classes[0], classes[2])      # a repetition
        self.assertNotEqual(classes[0], classes[1])   # its lower
        self.assertEqual(self.f5.GetOutputPort("class_count").Eval(context)[0],
                         2)
        self.assertEqual(self.f5.GetOutputPort("node_count").Eval(context)[0],
                         state.repertoire.n_nodes_)
        # The active node: the most likely node over every class (Eq 14),
        # numbered class after class, for any pose.
        q = np.array(state.recent[0])
        lls = np.concatenate([m.map_.log_likelihood(q)
                              for m in state.repertoire.classes_])
        self.assertEqual(F5._active_node(state, q), int(np.argmax(lls)))
        self.assertEqual(
            self.f5.GetOutputPort("active_node").Eval(context)[0],
            F5._active_node(state, state.recent[169 % len(state.recent)]))

    def test_nan_and_out_of_limit_angles_are_skipped_and_never_learned(self):
        clean = Simulator(self.diagram)
        clean.AdvanceTo(170 / FPS)
        clean_state = self.f5.state(self.f5.GetMyContextFromRoot(
            clean.get_context()))
        self.setUp(bad=(30, 31, 80, 140))
        simulator = Simulator(self.diagram)
        simulator.AdvanceTo(170 / FPS)
        state = self.f5.state(self.f5.GetMyContextFromRoot(
            simulator.get_context()))
        self.assertEqual(state.rejected_frames, 4)
        self.assertEqual([c for _, _, c in state.learned],
                         [c for _, _, c in clean_state.learned])
        for model in state.repertoire.classes_:
            self.assertTrue(np.all(np.isfinite(model.map_.means_)))
            self.assertLess(np.abs(model.map_.means_).max(), 3.2)

    def test_frozen_f5_classifies_and_learns_nothing(self):
        simulator = Simulator(self.diagram)
        simulator.AdvanceTo(170 / FPS)
        learned = self.f5.state(self.f5.GetMyContextFromRoot(
            simulator.get_context()))
        builder = DiagramBuilder()
        source = builder.AddSystem(Demonstrator())
        frozen = builder.AddSystem(F5(F5Config(covariance_floor=1e-3),
                                      joints=JOINTS, period=1 / FPS,
                                      learning=False,
                                      repertoire=learned.repertoire))
        builder.Connect(source.GetOutputPort("q"),
                        frozen.GetInputPort("q_sensed"))
        builder.Connect(source.GetOutputPort("segment"),
                        frozen.GetInputPort("segment"))
        simulator = Simulator(builder.Build())
        simulator.AdvanceTo(170 / FPS)
        context = frozen.GetMyContextFromRoot(simulator.get_context())
        state = frozen.state(context)
        self.assertEqual(state.learned, learned.learned)
        self.assertIs(state.repertoire, learned.repertoire)
        self.assertEqual(state.repertoire.n_nodes_,
                         learned.repertoire.n_nodes_)
        _, first, last = PLAN[-1]
        np.testing.assert_array_equal(
            frozen.GetOutputPort("motor_segment").Eval(context),
            [3, first, last, learned.learned[-1][2]])

    def test_learned_state_lives_in_the_context(self):
        simulator = Simulator(self.diagram)
        simulator.AdvanceTo(120 / FPS)
        fresh = self.f5.GetMyContextFromRoot(
            self.diagram.CreateDefaultContext())
        self.assertEqual(self.f5.state(fresh).repertoire.n_nodes_, 0)
        learned = self.f5.state(self.f5.GetMyContextFromRoot(
            simulator.get_context()))
        self.assertEqual(len(learned.learned), 2)
        self.assertFalse(any(k.endswith("_") for k in vars(self.f5)))


if __name__ == "__main__":
    unittest.main()


class Recall(LeafSystem):
    """Recalls ``c`` once, at frame ``at`` ([recalls so far, class])."""

    def __init__(self, c, at):
        super().__init__()
        self.DeclareVectorOutputPort(
            "recall", 6, lambda ctx, o: o.SetFromVector(
                [1, c, 1, 0, 0, at] if ctx.get_time() * FPS >= at - 1e-9
                else [0, -1, 0, 0, -1, -1]))


class TestImitation(unittest.TestCase):
    def test_desired_state_plays_the_recalled_primitive(self):
        builder = DiagramBuilder()
        source = builder.AddSystem(Demonstrator())
        f5 = builder.AddSystem(F5(F5Config(covariance_floor=1e-2),
                                  joints=JOINTS, period=1 / FPS))
        recall = builder.AddSystem(Recall(1, at=180))     # RAL180's class
        builder.Connect(source.GetOutputPort("q"), f5.GetInputPort("q_sensed"))
        builder.Connect(source.GetOutputPort("segment"),
                        f5.GetInputPort("segment"))
        builder.Connect(recall.get_output_port(),
                        f5.GetInputPort("recalled_class"))
        diagram = builder.Build()
        simulator = Simulator(diagram)
        context = f5.GetMyContextFromRoot(simulator.get_context())
        played = []
        for frame in range(170, 240):
            simulator.AdvanceTo(frame / FPS + 1e-6)
            played.append(f5.GetOutputPort("desired_state").Eval(context))
        played = np.array(played)
        state = f5.state(context)
        self.assertEqual([c for _, _, c in state.learned][1], 1)
        # Before the recall it holds the pose it had (RAR180's end).
        np.testing.assert_allclose(played[0, :NUM_JOINTS],
                                   make_action("RAR180").q_end, atol=1e-9)
        # Then it lowers the arm like the demonstration of RAL180.
        _, first, last = PLAN[1]
        demo = np.array([joint_angles(k) for k in range(first, last + 1)])
        moving = played[11:11 + last - first + 1, :NUM_JOINTS]
        self.assertLess(aligned_rms(moving[:, ARM_INDICES],
                                    demo[:, ARM_INDICES]), 0.05)
        np.testing.assert_allclose(played[-1, :NUM_JOINTS],
                                   make_action("RAL180").q_end, atol=0.05)
        self.assertTrue(np.all(played[-1, NUM_JOINTS:] == 0))


class Sequence(LeafSystem):
    """Names one behaviour at frame ``at``: its ``classes`` one after
    another (the behaviour level's ``motor_sequence``)."""

    def __init__(self, classes, at):
        super().__init__()
        named = pack(MotorSequence, count=1, length=len(classes), **{
            f"class_{i}": classes[i] if i < len(classes) else -1
            for i in range(MAX_BEHAVIOUR_PRIMITIVES)})
        self.DeclareVectorOutputPort(
            "motor_sequence", size(MotorSequence),
            lambda ctx, o: o.SetFromVector(
                named if ctx.get_time() * FPS >= at - 1e-9
                else np.zeros(size(MotorSequence))))


class TestBehaviourImitation(unittest.TestCase):
    def test_a_behaviour_is_played_as_one_movement(self):
        builder = DiagramBuilder()
        source = builder.AddSystem(Demonstrator())
        f5 = builder.AddSystem(F5(F5Config(covariance_floor=1e-2),
                                  joints=JOINTS, period=1 / FPS))
        # Lower, raise, lower, from where the babbling left the arm
        # (raised); -1, a class not known, is left out.
        named = builder.AddSystem(Sequence([1, 0, -1, 1], at=180))
        builder.Connect(source.GetOutputPort("q"), f5.GetInputPort("q_sensed"))
        builder.Connect(source.GetOutputPort("segment"),
                        f5.GetInputPort("segment"))
        builder.Connect(named.get_output_port(),
                        f5.GetInputPort("motor_sequence"))
        simulator = Simulator(builder.Build())
        context = f5.GetMyContextFromRoot(simulator.get_context())
        executed = []
        for frame in range(181, 320):
            simulator.AdvanceTo(frame / FPS + 1e-6)
            executed.append(f5.GetOutputPort("executed_class").Eval(
                context)[0])
        (count, start, n, classes), = f5.state(context).played_sequences
        self.assertEqual((count, start, classes), (1, 181, (1, 0, 1)))
        # One movement: each class's primitive straight after the last's.
        runs = [int(c) for k, c in enumerate(executed)
                if k == 0 or c != executed[k - 1]]
        self.assertEqual(runs, [1, 0, 1, -1])
        self.assertEqual(executed.index(-1), n)
        q = f5.GetOutputPort("desired_state").Eval(context)[:NUM_JOINTS]
        np.testing.assert_allclose(q, make_action("RAL180").q_end,
                                   atol=0.05)
