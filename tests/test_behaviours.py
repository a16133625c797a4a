"""Behaviours above the primitives: the repertoire's chains, the partner's
performance of them, the behaviour map and its scoring."""

import pathlib
import subprocess
import sys
import unittest

import numpy as np

from mns_drake.learning.behaviour_map import BehaviourMap, Chain, Recalled
from mns_drake.outputs.scoring.behaviours import (
    behaviour_row,
    learn_behaviours,
    performed_chains,
)
from mns_drake.pipeline.simulation import phase_schedule
from mns_drake.robot.actions import TABLE1, make_behaviour_schedule
from mns_drake.robot.repertoire import Behaviour, Repertoire, RepertoireError
from mns_drake.scenario import ScenarioError, load_scenario

ROOT = pathlib.Path(__file__).resolve().parents[1]
BEHAVIOURS = ROOT / "scenarios" / "behaviours.yaml"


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
                (["RAR180"], "behaviours.b.primitives", "two or more"),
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
        bmap = BehaviourMap(max_gap_frames=10)
        chains = bmap.chains([Recalled(0, 30, 1), Recalled(35, 60, 2),
                              Recalled(75, 90, 3), Recalled(92, 99, -1)])
        self.assertEqual(chains, [Chain(0, 60, (1, 2)),
                                  Chain(75, 99, (3, -1))])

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

    def test_a_chain_with_a_failed_recall_teaches_nothing(self):
        bmap = BehaviourMap().partial_fit(Chain(0, 9, (1, -1)), "clap")
        self.assertEqual(bmap.sequences_, {})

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
        found, unknown_seen = [], 0
        for c, (first, last) in performed:
            ps = schedule.primitives[c.first:c.first + c.length]
            classes = [labels.index(p.label) for p in ps]
            if c.behaviour is None and not c.watched:
                unknown_seen += 1
                if unknown_seen == 2:
                    classes = [labels.index("RBAF90"), labels.index(
                        "LBAF90")]
            found.append(Chain(first, last, tuple(classes)))
        bmap = learn_behaviours(BehaviourMap(), [found], performed)
        self.assertEqual(bmap.behaviours_, {"clap", "star"})
        row = behaviour_row(bmap, found, performed, trained=True)
        self.assertEqual((row["trials"], row["correct"], row["wrong"],
                          row["failed"]), (2, 2, 0, 0))
        self.assertEqual((row["unknown_trials"], row["unknown_rejected"]),
                         (2, 1))
        # Every chain of the view found nothing: all failed.
        empty = behaviour_row(bmap, [], performed, trained=False)
        self.assertEqual((empty["correct"], empty["failed"]), (0, 2))


    def test_learned_from_what_most_trained_views_agree_on(self):
        schedule = make_behaviour_schedule(
            names=["clap"], watched=1, repetitions=0, unknown_chains=0,
            duration_range_s=[1, 1], pause_range_s=[1, 1],
            rng=np.random.default_rng(0),
            repertoire=_with(clap=["RBAF90", "LBAF90"]))
        performed = performed_chains(schedule, 30.0)
        (_, (first, last)), = performed
        views = [[Chain(first, last, classes)] for classes in
                 ((7, -1), (7, 8), (7, 9), (7, 8))]
        bmap = learn_behaviours(BehaviourMap(), views, performed)
        self.assertEqual(list(bmap.sequences_), [(7, 8)])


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
