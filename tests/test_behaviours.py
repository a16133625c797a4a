"""Behaviours above the primitives: the repertoire's chains, the partner's
performance of them, the behaviour map and its scoring."""

import dataclasses
import pathlib
import subprocess
import sys
import unittest

import numpy as np
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder, LeafSystem

from mns_drake.areas.behaviours import Behaviours
from mns_drake.areas.events import NamedChain, Recall, pack, size
from mns_drake.learning.behaviour_map import (
    BehaviourMap,
    BehaviourStream,
    Chain,
    Named,
    Recalled,
)
from mns_drake.outputs.scoring.behaviours import (
    behaviour_row,
    performed_chains,
)
from mns_drake.pipeline.simulation import phase_schedule
from mns_drake.robot.actions import TABLE1, make_behaviour_schedule
from mns_drake.robot.repertoire import Behaviour, Repertoire, RepertoireError
from mns_drake.scenario import ScenarioError, load_scenario

ROOT = pathlib.Path(__file__).resolve().parents[1]
BEHAVIOURS = ROOT / "scenarios" / "behaviours.yaml"
FPS = 30.0


def _with(**behaviours):
    return Repertoire(TABLE1.poses, TABLE1.primitives, {
        name: Behaviour(name, "", tuple(chain))
        for name, chain in behaviours.items()})


class TestRepertoireBehaviours(unittest.TestCase):
    def test_a_chain_from_rest_to_rest_is_a_behaviour(self):
        r = _with(clap=["RBAF90", "LBAF90"],
                  wave=["RAR180", "RAL180", "RAR180", "RAL180"])
        self.assertEqual(r.behaviour_of(("RBAF90", "LBAF90")), "clap")
        self.assertIsNone(r.behaviour_of(("RAR180", "RAL180")))

    def test_bad_behaviours_name_their_field(self):
        for chain, field, words in (
                (["RAR180"], "behaviours.b.primitives", "2 to 8"),
                (["RAR180", "RAL180"] * 5, "behaviours.b.primitives",
                 "not 10"),
                (["RAR180", "XX"], "behaviours.b.primitives[1]",
                 "unknown primitive 'XX'"),
                (["RAR180", "LAL180"], "behaviours.b.primitives[1]",
                 "starts at 'l_side180'"),
                (["RAR180", "RAL180", "RAR90"], "behaviours.b.primitives",
                 "ends at 'r_sideways90'")):
            with self.assertRaises(RepertoireError) as caught:
                _with(b=chain)
            self.assertEqual(caught.exception.field, f"repertoire.{field}")
            self.assertIn(words, caught.exception.message)

    def test_two_behaviours_may_not_share_a_chain(self):
        with self.assertRaises(RepertoireError) as caught:
            _with(a=["RAR90", "RAL90"], b=["RAR90", "RAL90"])
        self.assertIn("behaviour 'a'", str(caught.exception))


class TestBehaviourSchedule(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.scenario = load_scenario([BEHAVIOURS])
        cls.schedule = phase_schedule(cls.scenario, "recall")

    def test_each_is_watched_first_then_performed_with_unknown_chains(self):
        b = self.scenario.recall.behaviours
        chains = self.schedule.chains
        watched = [c.behaviour for c in chains if c.watched]
        self.assertEqual(watched, b.names)
        self.assertTrue(all(c.watched for c in chains[:len(b.names)]))
        tests = [c.behaviour for c in chains if not c.watched]
        for name in b.names:
            self.assertEqual(tests.count(name), b.repetitions)
        self.assertEqual(tests.count(None), b.unknown_chains)
        repertoire = self.schedule.repertoire
        for c in chains:
            labels = tuple(p.label for p in self.schedule.primitives[
                c.first:c.first + c.length])
            self.assertEqual(repertoire.behaviour_of(labels), c.behaviour)

    def test_fluid_within_a_chain_and_a_pause_between(self):
        b = self.scenario.recall.behaviours
        p = self.schedule.primitives
        for c in self.schedule.chains:
            for k in range(c.first, c.first + c.length - 1):
                self.assertAlmostEqual(p[k].t1, p[k + 1].t0)
            last = c.first + c.length - 1
            if last + 1 < len(p):
                pause = p[last + 1].t0 - p[last].t1
                self.assertGreaterEqual(pause, b.pause_range_s[0])
                self.assertLessEqual(pause, b.pause_range_s[1])

    def test_the_same_rng_draws_the_same_performance(self):
        def draw(seed):
            return make_behaviour_schedule(
                names=["clap"], watched=1, repetitions=2, unknown_chains=3,
                duration_range_s=[1, 2], pause_range_s=[1, 1.5],
                rng=np.random.default_rng(seed),
                repertoire=_with(clap=["RBAF90", "LBAF90"]))
        self.assertEqual(draw(3), draw(3))
        self.assertNotEqual(draw(3), draw(4))


class TestBehaviourMap(unittest.TestCase):
    def test_a_pause_ends_a_chain(self):
        stream = BehaviourStream(BehaviourMap(max_gap_frames=10),
                                 max_wait_frames=40)
        for r in (Recalled(0, 30, 1), Recalled(35, 60, 2),
                  Recalled(75, 90, 3), Recalled(92, 99, -1)):
            stream.add(r, None)
        self.assertEqual([n.chain for n in stream.named_],
                         [Chain(0, 60, (1, 2))])
        self.assertEqual(stream.pending().chain, Chain(75, 99, (3, -1)))
        # Nothing more within the wait: the chain has ended.
        self.assertFalse(stream.due(139))
        stream.tick(140)
        self.assertEqual([n.chain for n in stream.named_],
                         [Chain(0, 60, (1, 2)), Chain(75, 99, (3, -1))])
        self.assertIsNone(stream.pending())

    def test_a_taught_chain_is_learned_then_named_when_seen_again(self):
        stream = BehaviourStream(BehaviourMap(max_gap_frames=10),
                                 max_wait_frames=40)
        for first, taught in ((0, "clap"), (100, None), (200, None)):
            stream.add(Recalled(first, first + 20, 4), taught)
            stream.add(Recalled(first + 25, first + 45, 5), taught)
            stream.tick(first + 90)
        self.assertEqual(stream.named_, [
            Named(Chain(0, 45, (4, 5)), "clap", True, learned=True),
            Named(Chain(100, 145, (4, 5)), "clap", False, sequence=(4, 5)),
            Named(Chain(200, 245, (4, 5)), "clap", False, sequence=(4, 5))])
        # A chain of the same primitives, one more: no behaviour.
        stream.add(Recalled(300, 320, 4), None)
        stream.add(Recalled(325, 345, 5), None)
        stream.add(Recalled(350, 370, 4), None)
        self.assertEqual(stream.pending(),
                         Named(Chain(300, 370, (4, 5, 4)), None, False))

    def test_the_wait_must_outlast_the_gap(self):
        with self.assertRaisesRegex(ValueError, "max_wait_frames"):
            BehaviourStream(BehaviourMap(max_gap_frames=10),
                            max_wait_frames=10)

    def test_learned_once_named_exactly_and_nothing_else(self):
        bmap = BehaviourMap().partial_fit(Chain(0, 9, (1, 2, 1, 2)), "wave")
        bmap.partial_fit(Chain(0, 9, (3, 4)), "clap")
        self.assertEqual(bmap.predict(Chain(50, 70, (1, 2, 1, 2))), "wave")
        self.assertEqual(bmap.behaviours_, {"wave", "clap"})
        # Its half, its reverse, one primitive more: no behaviour learned.
        for classes in ((1, 2), (2, 1, 2, 1), (1, 2, 1, 2, 3)):
            self.assertIsNone(bmap.predict(Chain(0, 9, classes)), classes)

    def test_a_failed_recall_is_no_evidence_either_way(self):
        bmap = BehaviourMap(max_failed=1)
        bmap.partial_fit(Chain(0, 9, (1, 2, 1, 2)), "wave")
        bmap.partial_fit(Chain(0, 9, (1, 2, 3, 2)), "salute")
        bmap.partial_fit(Chain(0, 9, (3, 4)), "clap")
        # One failed where the rest agree with one behaviour alone: it.
        self.assertEqual(bmap.predict(Chain(0, 9, (1, -1, 1, 2))), "wave")
        self.assertEqual(bmap.predict(Chain(0, 9, (-1, 4))), "clap")
        # Agreeing with two behaviours, disagreeing, two failed, all
        # failed: none.
        for classes in ((1, 2, -1, 2), (1, -1, 3, 3), (1, -1, -1, 2),
                        (-1, -1)):
            self.assertIsNone(bmap.predict(Chain(0, 9, classes)), classes)
        strict = BehaviourMap(max_failed=0)
        strict.sequences_ = bmap.sequences_
        self.assertIsNone(strict.predict(Chain(0, 9, (1, -1, 1, 2))))

    def test_a_failed_recall_watched_is_learned_as_not_known(self):
        bmap = BehaviourMap(max_failed=1)
        bmap.partial_fit(Chain(0, 9, (4, 5, 24, -1)), "star")
        bmap.partial_fit(Chain(0, 9, (4, 5, 26, 27)), "other")
        self.assertEqual(bmap.predict(Chain(0, 9, (4, 5, 24, 25))), "star")
        # What is imitated: the learned classes, the one not known there
        # taken from the chain.
        self.assertEqual(bmap.match(Chain(0, 9, (4, 5, 24, 25))),
                         ("star", (4, 5, 24, 25)))
        self.assertEqual(bmap.match(Chain(0, 9, (4, 5, 24, -1))),
                         ("star", (4, 5, 24, -1)))
        self.assertEqual(bmap.match(Chain(0, 9, (4, 5, 26, -1))),
                         ("other", (4, 5, 26, 27)))
        # Not known at two places (its and the chain's), or disagreeing
        # where both know: none.
        for classes in ((4, -1, 24, 25), (4, 5, 23, 25)):
            self.assertIsNone(bmap.predict(Chain(0, 9, classes)), classes)
        # Two failed, or all: too little to learn.
        for classes in ((1, -1, -1, 2), (-1,)):
            bmap.partial_fit(Chain(0, 9, classes), "x")
        self.assertNotIn("x", bmap.behaviours_)

    def test_a_bad_gap_is_refused(self):
        with self.assertRaisesRegex(ValueError, "max_gap_frames"):
            BehaviourMap(max_gap_frames=-1)
        with self.assertRaisesRegex(ValueError, "max_failed"):
            BehaviourMap(max_failed=-1)


class TestBehaviourScoring(unittest.TestCase):
    def test_rows_count_right_wrong_failed_and_rejected(self):
        repertoire = _with(clap=["RBAF90", "LBAF90"],
                           star=["BAR90", "BAL90", "BAR180", "BAL180"])
        schedule = make_behaviour_schedule(
            names=["clap", "star"], watched=1, repetitions=1,
            unknown_chains=2, duration_range_s=[1, 1],
            pause_range_s=[1, 1], rng=np.random.default_rng(0),
            repertoire=repertoire)
        performed = performed_chains(schedule, 30.0)
        # The observer recalls each chain's primitives, each class the
        # index of its label, but the second unknown chain's first one as
        # clap's first primitive.
        labels = list(repertoire.labels)
        stream = BehaviourStream(BehaviourMap(max_gap_frames=10),
                                 max_wait_frames=40)
        unknown_seen = 0
        for c, _ in performed:
            ps = schedule.primitives[c.first:c.first + c.length]
            classes = [labels.index(p.label) for p in ps]
            if c.behaviour is None and not c.watched:
                unknown_seen += 1
                if unknown_seen == 2:
                    classes = [labels.index("RBAF90"), labels.index(
                        "LBAF90")]
            for p, k in zip(ps, classes):
                stream.add(Recalled(round(p.t0 * 30), round(p.t1 * 30), k),
                           c.behaviour if c.watched else None)
        stream.tick(10 ** 6)
        found = stream.named_
        row = behaviour_row(found, performed, trained=True)
        self.assertEqual(row["learned"], ["clap", "star"])
        self.assertEqual((row["trials"], row["correct"], row["wrong"],
                          row["failed"]), (2, 2, 0, 0))
        self.assertEqual((row["unknown_trials"], row["unknown_rejected"]),
                         (2, 1))
        # Every chain of the view found nothing: all failed.
        empty = behaviour_row([], performed, trained=False)
        self.assertEqual((empty["correct"], empty["failed"]), (0, 2))
        # A test chain that ran into the teacher's is not answered by the
        # teacher's name.
        (c, span), = [(c, s) for c, s in performed if c.watched
                      and c.behaviour == "clap"]
        merged = [Named(Chain(span[0], span[1] + 200, (1, 2)), "clap",
                        True)]
        row = behaviour_row(merged, [(dataclasses.replace(
            c, watched=False), (span[1] + 50, span[1] + 150))],
            trained=True)
        self.assertEqual((row["correct"], row["failed"]), (0, 1))

class _Recalls(LeafSystem):
    """PF's or AIP's ``recall`` of a plan: (first, last, class) of each
    primitive, each reported ``delay`` frames after it ends."""

    def __init__(self, plan, delay=5):
        super().__init__()
        self._plan, self._delay = plan, delay
        self.DeclareVectorOutputPort("recall", size(Recall), self._calc,
                                     prerequisites_of_calc={
                                         self.time_ticket()})

    def _calc(self, context, output):
        frame = round(context.get_time() * FPS)
        done = [p for p in self._plan if p[1] + self._delay <= frame]
        if not done:
            output.SetFromVector(pack(Recall, count=0, response=-1,
                                      confidence=0, failed=0, first=-1,
                                      last=-1))
            return
        first, last, c = done[-1]
        output.SetFromVector(pack(Recall, count=len(done), response=c,
                                  confidence=1, failed=c < 0, first=first,
                                  last=last))


class TestBehaviourLevel(unittest.TestCase):
    def test_taught_once_then_named_in_the_diagram(self):
        # clap taught over frames 0-60, then performed, then a chain that
        # is no behaviour, each chain 2 s after the last.
        plan = [(0, 25, 3), (26, 55, 4), (120, 150, 3), (151, 175, 4),
                (240, 270, 4), (271, 300, 3)]
        builder = DiagramBuilder()
        level = builder.AddSystem(Behaviours(
            names=["wave", "clap"], streams=["v0", "v1"], period=1 / FPS,
            max_gap_frames=15, max_wait_frames=60))
        for s in ("v0", "v1"):
            recalls = builder.AddSystem(_Recalls(
                plan if s == "v0" else plan[:4]))
            builder.Connect(recalls.get_output_port(),
                            level.GetInputPort(f"recall_{s}"))
        taught = builder.AddSystem(_Taught(until=100))
        builder.Connect(taught.get_output_port(),
                        level.GetInputPort("taught_behaviour"))
        simulator = Simulator(builder.Build())
        context = level.GetMyContextFromRoot(simulator.get_context())
        for frame, want in ((200, (1, 1, 1)), (240, (2, 1, 0))):
            # The taught chain, then the next: named once nothing more of
            # it came for max_wait_frames.
            simulator.AdvanceTo(frame / FPS)
            latest = NamedChain(level.GetOutputPort("behaviour_v0").Eval(
                context))
            self.assertEqual((latest.count, latest.behaviour, latest.taught),
                             want)
        simulator.AdvanceTo(400 / FPS)
        named = level.named(context)
        self.assertEqual([(n.behaviour, n.taught) for n in named["v0"]],
                         [("clap", True), ("clap", False), (None, False)])
        # Each stream on its own: v1 saw clap taught and clap again.
        self.assertEqual([(n.behaviour, n.taught) for n in named["v1"]],
                         [("clap", True), ("clap", False)])
        latest = NamedChain(level.GetOutputPort("behaviour_v0").Eval(context))
        self.assertEqual((latest.count, latest.first, latest.last,
                          latest.behaviour), (3, 240, 300, -1))


class _Taught(LeafSystem):
    """The teacher naming clap (index 1) until frame ``until``."""

    def __init__(self, until):
        super().__init__()
        self.DeclareVectorOutputPort(
            "taught_behaviour", 1, lambda c, o: o.SetAtIndex(
                0, 1 if c.get_time() * FPS < until else -1),
            prerequisites_of_calc={self.time_ticket()})


class TestBehaviourValidation(unittest.TestCase):
    def test_bad_recall_of_behaviours_is_refused_in_one_line(self):
        for text, words in (
                ("{recall: {behaviours: {names: [jump]}}}",
                 "recall.behaviours.names[0]' = 'jump'"),
                ("{recall: {behaviours: {names: [clap, clap]}}}",
                 "each behaviour once"),
                ("{recall: {behaviours: {watched: 0}}}",
                 "recall.behaviours.watched"),
                ("{recall: {behaviours: {chain_gap_s: 1.2}}}",
                 "recall.behaviours.chain_gap_s"),
                ("{repertoire: {behaviours: {b: {primitives: [RAR90, "
                 "LAL90]}}}}", "repertoire.behaviours.b.primitives[1]")):
            with self.assertRaises(ScenarioError) as caught:
                load_scenario([BEHAVIOURS], overrides=text)
            self.assertIn(words, str(caught.exception))
            self.assertNotIn("\n", str(caught.exception))

    def test_the_cli_exits_2_on_an_unknown_behaviour(self):
        run = subprocess.run(
            [sys.executable, "-m", "mns_drake.cli", "run", "--set",
             "{recall: {behaviours: {names: [jump]}}}",
             "--out", "/nonexistent/never"], capture_output=True, text=True)
        self.assertEqual(run.returncode, 2, run.stderr)
        self.assertIn("recall.behaviours.names[0]", run.stderr)
        self.assertEqual(len(run.stderr.strip().splitlines()), 1)


if __name__ == "__main__":
    unittest.main()
