"""PF, STSa and AIP as LeafSystems: association learning, then recall.

A synthetic source plays what STSp and F5 would report: per view, slow
features along each primitive's path (each view sees them through its own
linear map: STSp is view-dependent) and segments found a few frames after
they end (each view cuts them a little differently, and may see a
primitive as two episodes), and F5's motor segments.
"""

import unittest

import numpy as np
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder, LeafSystem

from mns_drake.areas.aip import AIP
from mns_drake.areas.pf import PF
from mns_drake.areas.stsa import STSa
from mns_drake.areas.visual_memory import Stream
from mns_drake.scenario import PFConfig, STSaConfig

FPS = 30.0
N = 4
POSES = {"a": np.zeros(N), "b": np.array([2.0, 2, 0, 0]),
         "c": np.array([0.0, -2, 2, 1])}
# Motor class -> (from pose, to pose): a raise, its lower, and another.
CLASSES = {0: ("a", "b"), 1: ("b", "a"), 2: ("a", "c")}
VIEW_MAPS = {"v0": np.eye(N),
             "v1": np.random.default_rng(5).normal(size=(N, N))
             + 2 * np.eye(N)}


def make_plan(order, durations, pause=12):
    plan, t = [], 10
    for c, n in zip(order, durations):
        plan.append((c, t, t + n - 1))
        t += n + pause
    return plan


SPLIT_GAP = 6   # frames a split primitive's two episodes are apart


class Source(LeafSystem):
    """Features and segments of ``plan`` for each view; ``shift`` moves a
    view's cut (frames); ``split[view]``: the plan's primitives that view
    sees as two episodes, SPLIT_GAP frames apart half way."""

    def __init__(self, plan, views, shift, split=None):
        super().__init__()
        self._plan, self._shift = plan, shift
        self._split = split or {}
        for v, map_to in views.items():
            self.DeclareVectorOutputPort(
                f"features_{v}", N, lambda c, o, M=VIEW_MAPS[map_to]:
                o.SetFromVector(M @ self.pose(self.frame(c))))
            self.DeclareVectorOutputPort(
                f"segment_{v}", 3, lambda c, o, v=v: o.SetFromVector(
                    self.segment(self.frame(c), shift.get(v, 0),
                                 self._split.get(v, ()))))
        self.DeclareVectorOutputPort(
            "motor_segment", 4, lambda c, o: o.SetFromVector(
                self.motor(self.frame(c))))

    @staticmethod
    def frame(context):
        return int(round(context.get_time() * FPS))

    def pose(self, frame):
        q = POSES[CLASSES[self._plan[0][0]][0]]
        for c, first, last in self._plan:
            start, end = (POSES[p] for p in CLASSES[c])
            if frame >= first:
                s = min(1.0, (frame - first) / (last - first))
                q = start + (3 * s**2 - 2 * s**3) * (end - start)
        return q

    def segment(self, frame, shift, split=()):
        episodes = []
        for k, (_, f, l) in enumerate(self._plan):
            if k in split:
                middle = (f + l) // 2
                episodes += [(f, middle - SPLIT_GAP // 2),
                             (middle + SPLIT_GAP // 2, l)]
            else:
                episodes.append((f, l))
        done = [(f + shift, l + shift) for f, l in episodes
                if l + shift + 3 <= frame]
        return [len(done), *(done[-1] if done else (-1, -1))]

    def motor(self, frame):
        done = [(f, l, c) for c, f, l in self._plan if l + 2 <= frame]
        return [len(done), *(done[-1] if done else (-1, -1, -1))]


def build(plan, *, learning, views, shift, learned=None, split=None):
    builder = DiagramBuilder()
    source = builder.AddSystem(Source(plan, views, shift, split))
    streams = [Stream(v, v if v in VIEW_MAPS else "v1") for v in views]
    learned = learned or {}
    pf = builder.AddSystem(PF(PFConfig(initial_covariance=3.0),
                              n_features=N, period=1 / FPS,
                              learning=learning, memory=learned.get("pf")))
    stsa = builder.AddSystem(STSa(
        STSaConfig(initial_covariance=3.0), streams=streams, n_features=N,
        period=1 / FPS, learning=learning, memory=learned.get("stsa"),
        responses=learned.get("units")))
    aip = builder.AddSystem(AIP(streams=list(views), period=1 / FPS,
                                learning=learning,
                                memory=learned.get("aip")))
    for area, names in ((pf, ["v0"]), (stsa, list(views))):
        for v in names:
            builder.Connect(source.GetOutputPort(f"features_{v}"),
                            area.GetInputPort(f"slow_features_{v}"))
            builder.Connect(source.GetOutputPort(f"segment_{v}"),
                            area.GetInputPort(f"segment_{v}"))
        builder.Connect(source.GetOutputPort("motor_segment"),
                        area.GetInputPort("motor_segment"))
    for v in views:
        builder.Connect(stsa.GetOutputPort(f"recall_{v}"),
                        aip.GetInputPort(f"unit_{v}"))
    builder.Connect(stsa.GetOutputPort("learned_pair"),
                    aip.GetInputPort("learned_pair"))
    diagram = builder.Build()
    simulator = Simulator(diagram)
    simulator.AdvanceTo((plan[-1][2] + 20) / FPS)
    context = simulator.get_context()
    return pf, stsa, aip, (lambda system: system.GetMyContextFromRoot(
        context))


class TestPathways(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        babble = make_plan([0, 1, 2, 0, 1, 2], [40, 35, 45, 30, 50, 38])
        # v1 sees the second primitive (a lower) as two episodes.
        pf, stsa, aip, mine = build(babble, learning=True,
                                    views={"v0": "v0", "v1": "v1"},
                                    shift={"v1": 2}, split={"v1": {1}})
        cls.pf_state = pf.state(mine(pf))
        cls.stsa_state = stsa.state(mine(stsa))
        cls.learned = {"pf": cls.pf_state.memory,
                       "stsa": cls.stsa_state.memory,
                       "units": cls.stsa_state.responses,
                       "aip": aip.memory(mine(aip))}

    def test_association_learns_each_view_under_the_motor_class(self):
        self.assertEqual(len(self.pf_state.learned), 6)
        self.assertEqual(self.pf_state.unpaired, 0)
        self.assertEqual(sorted(self.pf_state.memory.memory_),
                         ["v0:0", "v0:1", "v0:2"])
        self.assertEqual(self.pf_state.memory.recall_hetero("v0:1"), 1)
        # STSa: a visual class per view and class, one unit per class
        # shared by the views, and AIP links each unit to its class.
        self.assertEqual(len(self.stsa_state.memory.memory_), 6)
        units = self.stsa_state.responses
        self.assertEqual(sorted(units), [0, 1, 2])
        for c, u in units.items():
            self.assertEqual(self.stsa_state.memory.recall_hetero(f"v0:{c}"),
                             u)
            self.assertEqual(self.stsa_state.memory.recall_hetero(f"v1:{c}"),
                             u)
            self.assertEqual(self.learned["aip"].recall_hetero(u), c)

    def test_episodes_of_one_primitive_are_one_sequence(self):
        # v1's two episodes of the first lower pair with one motor segment:
        # one sequence from the first's start to the second's end.
        self.assertEqual(self.stsa_state.joined, 1)
        self.assertEqual(self.stsa_state.memory.memory_["v1:1"].n_sequences_,
                         2)
        _, first, last = make_plan([0, 1, 2, 0, 1, 2],
                                   [40, 35, 45, 30, 50, 38])[1]
        spans = [e[1:3] for e in self.stsa_state.learned
                 if e[0] == "v1" and e[3] == "v1:1"]
        self.assertIn((first + 2, last + 2), spans)
        self.assertEqual(len(self.stsa_state.learned), 12)

    def test_a_primitive_seen_as_two_episodes_is_recalled_once(self):
        plan = make_plan([0, 1, 2], [44, 40, 36])
        pf, stsa, aip, mine = build(plan, learning=False,
                                    views={"v0": "v0", "v1": "v1"},
                                    shift={}, learned=self.learned,
                                    split={"v1": {0, 1}})
        records = stsa.state(mine(stsa)).recalls["v1"]
        units = self.learned["units"]
        self.assertEqual([r.response for r in records],
                         [units[c] for c, _, _ in plan])
        self.assertEqual([(r.first, r.last, r.episodes) for r in records],
                         [(f, l, 1 + (k < 2))
                          for k, (_, f, l) in enumerate(plan)])
        # The count of recalls is the primitives', not the episodes'.
        self.assertEqual(aip.GetOutputPort("recall_v1").Eval(
            mine(aip))[0], len(plan))

    def test_recall_of_new_speeds_and_order_from_every_view(self):
        plan = make_plan([2, 0, 1, 0, 1], [30, 55, 28, 44, 36])
        views = {"v0": "v0", "v1": "v1", "v9": "v1"}   # v9: seen as v1
        pf, stsa, aip, mine = build(plan, learning=False, views=views,
                                    shift={"v1": -1, "v9": 1},
                                    learned=self.learned)
        truth = [c for c, _, _ in plan]
        records = pf.state(mine(pf)).recalls["v0"]
        self.assertEqual([r.response for r in records], truth)
        self.assertEqual(list(pf.GetOutputPort("recall_v0").Eval(
            mine(pf))[:2]), [len(plan), truth[-1]])
        for v in views:
            count, c, confidence, failed, first, last = aip.GetOutputPort(
                f"recall_{v}").Eval(mine(aip))
            self.assertEqual((count, c, failed), (len(plan), truth[-1], 0), v)
            seen = stsa.state(mine(stsa)).recalls[v][-1]
            self.assertEqual((first, last), (seen.first, seen.last), v)
            self.assertGreater(confidence, 0.0)
        # Nothing is learned in recall.
        self.assertEqual(len(pf.state(mine(pf)).memory.memory_), 3)

    def _last_frame_loose(self, label):
        """A sequence ``label`` learned, its last frame moved to between
        the own test (0.95) and the memory's vigilance (0.85) of its state
        under Y (a match of 0.9); and the class's HMM."""
        hmm = self.stsa_state.memory.memory_[label]
        V = self.stsa_state.sequences[label][0][3].copy()
        path, _ = hmm.decode(V)
        radius = np.sqrt(-2 * np.log(0.9) * np.diag(hmm.gaussians.Y_)[0])
        V[-1] = hmm.gaussians.means_[path[-1]] + radius * np.eye(N)[0]
        return V, hmm

    def test_a_cameras_own_classes_get_a_second_try_with_one_loose_end(self):
        # A sequence of v1's class for motor class 0, its last frame
        # loose; then the same with its middle moved too.
        memory = self.stsa_state.memory
        label = "v1:0"
        V, hmm = self._last_frame_loose(label)
        off_path = V.copy()
        off_path[3:-3] += 1.5
        loose = dict(end_vigilance=(0.95, 0.85))
        self.assertEqual(hmm.resonance(V, end_vigilance=0.95), 0.0)
        self.assertGreater(hmm.resonance(V, **loose, path_vigilance=0.9), 0)
        self.assertGreater(hmm.resonance(off_path, **loose), 0.0)
        self.assertEqual(hmm.resonance(off_path, **loose,
                                       path_vigilance=0.9), 0.0)

        def recall(V, retry):
            stream = Stream("v1", "v1", end_vigilance=(0.95,),
                            path_vigilance=0.72, retry=retry)
            stsa = STSa(STSaConfig(initial_covariance=3.0), streams=[stream],
                        n_features=N, period=1 / FPS, learning=False,
                        memory=memory)
            stsa._frames = lambda st, s, first, last: V
            return stsa._recall_sequence(self.stsa_state, stream, 0,
                                         len(V) - 1)

        retry = ((0.95, 0.85), 0.9)
        self.assertIsNone(recall(V, None).label)
        record = recall(V, retry)
        self.assertEqual(record.label, label)
        self.assertEqual(record.response, self.stsa_state.responses[0])
        self.assertIsNone(recall(off_path, retry).label)

    def test_a_fallback_is_held_to_the_streams_end_tests(self):
        # A camera whose own classes know nothing, its fallback v1's: a
        # sequence of v1's class for motor class 0 with its last frame
        # between the memory's vigilance (0.85) and 0.95 is recalled by
        # the fallback at the memory's vigilance, and not when the
        # stream's end test is 0.95.
        memory = self.stsa_state.memory
        label = "v1:0"
        V, _ = self._last_frame_loose(label)

        def recall(end_vigilance):
            streams = [Stream("far", "none", fallback="far_tolerant",
                              end_vigilance=end_vigilance),
                       Stream("far_tolerant", "v1", fallback_only=True)]
            stsa = STSa(STSaConfig(initial_covariance=3.0), streams=streams,
                        n_features=N, period=1 / FPS, learning=False,
                        memory=memory)
            stsa._frames = lambda st, s, first, last: V
            return stsa._recall_sequence(self.stsa_state, streams[0], 0,
                                         len(V) - 1)

        self.assertEqual(recall(()).label, label)
        self.assertIsNone(recall((0.95,)).label)

    def test_pf_tests_the_path_of_what_it_recalls(self):
        # A primitive that starts and ends as v0's class for motor class 0
        # and leaves its path between (from the front, a raise overhead
        # through the front against one through the side) is that class
        # to the end tests alone, and not to PF's path test.
        V = self.pf_state.sequences["v0:0"][0][3]
        off_path = V.copy()
        off_path[3:-3] += 1.5

        def recall(V, path_vigilance):
            stream = Stream("v0", "v0", path_vigilance=path_vigilance)
            pf = PF(PFConfig(initial_covariance=3.0), streams=[stream],
                    n_features=N, period=1 / FPS, learning=False,
                    memory=self.pf_state.memory)
            pf._frames = lambda st, s, first, last: V
            return pf._recall_sequence(self.pf_state, stream, 0,
                                       len(V) - 1).label

        self.assertEqual(recall(off_path, None), "v0:0")
        self.assertIsNone(recall(off_path, 0.8))
        self.assertEqual(recall(V, 0.8), "v0:0")

    def test_a_cameras_own_answer_is_checked_by_its_fallbacks_class(self):
        # v0's own classes take v0's sequence for motor class 0. The
        # answer stands when the fallback's (v1's) class 0 resonates with
        # the fallback's frames too; when those frames are another
        # primitive's (from behind, both arms raised look like one arm in
        # the frames, not in the body parts), the fallback's classes answer
        # instead, and nothing when they match none of them.
        def sequence(label):
            return self.stsa_state.sequences[label][0][3]

        def recall(W, check):
            streams = [Stream("v0", "v0", fallback="v0_tolerant",
                              fallback_check_vigilance=check),
                       Stream("v0_tolerant", "v1", fallback_only=True)]
            stsa = STSa(STSaConfig(initial_covariance=3.0), streams=streams,
                        n_features=N, period=1 / FPS, learning=False,
                        memory=self.stsa_state.memory)
            frames = {"v0": sequence("v0:0"), "v0_tolerant": W}
            stsa._frames = lambda st, s, first, last: frames[s]
            return stsa._recall_sequence(self.stsa_state, streams[0], 0,
                                         len(frames["v0"]) - 1).label

        self.assertEqual(recall(sequence("v1:2"), None), "v0:0")
        self.assertEqual(recall(sequence("v1:0"), 0.8), "v0:0")
        self.assertEqual(recall(sequence("v1:2"), 0.8), "v1:2")
        self.assertIsNone(recall(sequence("v1:0") + 5.0, 0.8))

    def test_the_scenarios_vigilance_per_feature_reaches_the_memory(self):
        # stsa.vigilance_features: the area's new memory states its
        # vigilances for that many features (learning/tgar_am.py).
        for m in (0, 8):
            stsa = STSa(STSaConfig(vigilance_features=m),
                        streams=[Stream("v1", "v1")], n_features=N,
                        period=1 / FPS, learning=True)
            memory = stsa.state(stsa.CreateDefaultContext()).memory
            self.assertEqual(memory.vigilance_features, m)

    def test_an_unknown_primitive_fails_explicitly(self):
        CLASSES[3] = ("c", "b")
        try:
            pf, stsa, aip, mine = build(make_plan([3], [40]), learning=False,
                                        views={"v0": "v0"}, shift={},
                                        learned=self.learned)
        finally:
            del CLASSES[3]
        count, c, _, failed, *_ = pf.GetOutputPort("recall_v0").Eval(
            mine(pf))
        self.assertEqual((count, c, failed), (1, -1, 1))
        count, c, _, failed, *_ = aip.GetOutputPort("recall_v0").Eval(
            mine(aip))
        self.assertEqual((count, c, failed), (1, -1, 1))


if __name__ == "__main__":
    unittest.main()
