"""Babbling, association and recall in shards: how they are dealt, what
a shard builds, and that a sharded babbling and association learn and log
what one process does.
(That a sharded recall reports what one process does is in test_run.py:
its quick run is sharded over two workers, its recall command is not.)"""

import os
import pathlib
import pickle
import unittest

import dask
import numpy as np

from mns_drake.diagram.build import BuildMnsDiagram
from mns_drake.diagram.phase_types import Learned, Replay, Shard, untrained
from mns_drake.diagram.playback import Playback
from mns_drake.distributed import shards
from mns_drake.distributed.cluster import dask_client
from mns_drake.distributed.shards import COST, babbling_shards, recall_shards
from mns_drake.pipeline import experiment
from mns_drake.pipeline.simulation import phase_schedule
from mns_drake.scenario import Scenario, load_scenario

TINY = pathlib.Path(__file__).parent / "sweeps" / "tiny.yaml"


class TestRecallShards(unittest.TestCase):
    def test_every_view_and_noisy_stream_once(self):
        scenario = Scenario()
        views = [p.name for p in scenario.perspectives]
        noise = list(scenario.noise_streams())
        for n in (1, 2, 3, 7):
            shards = recall_shards(scenario, n)
            self.assertEqual(len(shards), n)
            self.assertEqual(sorted(v for s in shards for v in s.views),
                             sorted(views))
            self.assertEqual(sorted(x for s in shards for x in s.noise),
                             sorted(noise))
            # Dealt by cost: no shard costs more than another by more
            # than the costliest unit.
            costs = [len(s.views) * COST["view"] + sum(
                COST["denoised"] if x.endswith("median3")
                and not x.startswith("v0_sp00") else COST["noise"]
                for x in s.noise) for s in shards]
            self.assertLessEqual(max(costs) - min(costs), COST["denoised"])
        self.assertEqual(len(recall_shards(scenario, 1000)),
                         len(views) + len(noise))

    def test_a_shard_builds_the_self_view_and_its_share(self):
        scenario = load_scenario([str(TINY)], overrides=(
            "{recall: {salt_pepper: [0.0, 0.2]}}"))
        learned = untrained(scenario)
        shard = Shard(views=(), noise=("v0_sp20_median3",))
        mns = BuildMnsDiagram(scenario=scenario, phase="recall",
                              learned=learned, shard=shard,
                              schedule=phase_schedule(scenario, "recall"))
        self.assertEqual(list(mns.scene.cameras), ["v0"])
        self.assertEqual(sorted(mns.stsp), ["v0", "v0_sp20_median3"])
        # The self view's pathway and F5's imitation, in every shard.
        self.assertIsNotNone(mns.f5)
        self.assertIn("recall_v0_sp20_median3_clean_cut",
                      [mns.pf.get_output_port(i).get_name()
                       for i in range(mns.pf.num_output_ports())])
        with self.assertRaisesRegex(ValueError, "self view"):
            BuildMnsDiagram(scenario=scenario, phase="recall",
                            learned=learned, shard=Shard(self_view=False),
                            schedule=phase_schedule(scenario, "recall"))
        with self.assertRaisesRegex(ValueError, "only the association"):
            BuildMnsDiagram(scenario=scenario, phase="recall",
                            learned=learned, replay=Replay((), {}),
                            schedule=phase_schedule(scenario, "recall"))


# Two perspectives with moving cameras: in two shards the self view and
# v2 are one, v1 the other (v2 is the second camera to move).
TWO_VIEWS = ("{perspectives: [{name: v1, azimuth_deg: 90.0}, "
             "{name: v2, azimuth_deg: 180.0}], "
             "viewpoint_variety: {azimuth_deg: 15.0, elevation_deg: 5.0}}")


class TestBabblingShards(unittest.TestCase):
    def test_every_trained_view_once_the_self_view_first(self):
        scenario = Scenario()
        trained = [p.name for p in scenario.perspectives if p.trained]
        for n in (1, 2, 3):
            parts = babbling_shards(scenario, n)
            self.assertEqual(len(parts), n)
            self.assertEqual(sorted(v for s in parts for v in s.views),
                             sorted(trained))
            self.assertEqual([s.self_view for s in parts],
                             [True] + [False] * (n - 1))
        # One shard a view, and one for the self view, at most.
        self.assertEqual(len(babbling_shards(scenario, 100)),
                         len(trained) + 1)

    def test_a_shard_without_the_self_view(self):
        scenario = load_scenario([str(TINY)], overrides=TWO_VIEWS)
        schedule = phase_schedule(scenario, "babbling")
        whole = BuildMnsDiagram(scenario=scenario, schedule=schedule)
        first, other = babbling_shards(scenario, 2)
        self.assertEqual((first.views, other.views), (("v2",), ("v1",)))
        mns = BuildMnsDiagram(scenario=scenario, schedule=schedule,
                              shard=other)
        self.assertIsNone(mns.f5)
        self.assertEqual(list(mns.stsp), ["v1"])
        # The head camera is never rendered there.
        self.assertEqual(mns.share_columns, ("v1", "v1_moving"))
        self.assertEqual(whole.share_columns,
                         ("v0", "v1", "v2", "v1_moving", "v2_moving"))
        # v2 moves as it does in the whole diagram, though it is the only
        # camera that moves in its shard.
        mine = BuildMnsDiagram(scenario=scenario, schedule=schedule,
                               shard=first)
        viewpoints = [m.scene.diagram.GetSubsystemByName(
            "moving_viewpoints") for m in (whole, mine)]
        for frame in (1, 7, 300):
            np.testing.assert_array_equal(
                viewpoints[0].pose(1, frame).GetAsMatrix4(),
                viewpoints[1].pose(0, frame).GetAsMatrix4())

    def test_sharded_babbling_learns_what_one_process_does(self):
        scenario = load_scenario([str(TINY)], overrides=TWO_VIEWS)
        _, one, walls_one = experiment.run_babbling(scenario=scenario)
        with shards.engine(workers=2) as client:
            mns, many, walls = experiment.run_babbling(scenario=scenario,
                                                       client=client)
        self.assertEqual((len(walls_one), len(walls)), (1, 2))
        self.assertEqual(list(many.stsp), ["v0", "v1", "v2"])
        self.assertEqual(list(many.logs), list(one.logs))
        for name, (t, x) in one.logs.items():
            np.testing.assert_array_equal(many.logs[name][0], t, err_msg=name)
            np.testing.assert_array_equal(many.logs[name][1], x, err_msg=name)
        for view, channel in one.stsp.items():
            other = many.stsp[view]
            self.assertEqual(other.segmenter_.segments_,
                             channel.segmenter_.segments_, view)
            np.testing.assert_array_equal(other.model.W_, channel.model.W_)
            if channel.tolerant_model is not None:
                np.testing.assert_array_equal(other.tolerant_model.W_,
                                              channel.tolerant_model.W_)
        self.assertTrue(len(one.f5.learned) > 0)
        self.assertEqual(many.f5.learned, one.f5.learned)
        for (_t1, a), (_t2, b) in zip(one.snapshots, many.snapshots):
            self.assertEqual(list(a), list(b))
            for view in a:
                np.testing.assert_array_equal(a[view], b[view])
        self.assertIn("<html", many.recording.lower())


class TestAssociationShards(unittest.TestCase):
    # Viewpoint variety in both phases: the shards' moving cameras and the
    # views' view-tolerant features are replayed too.
    SCENARIO = TWO_VIEWS[:-1] + (
        ", viewpoint_variety: {azimuth_deg: 15.0, elevation_deg: 5.0, "
        "phases: [babbling, association]}}")

    def test_a_playback_answers_with_the_sample_of_the_step(self):
        period = 1 / 30
        t = np.arange(5) * period
        x = np.arange(10.0).reshape(5, 2)
        playback = Playback({"y": (t, x)}, period=period)
        context = playback.CreateDefaultContext()
        for step, jitter in ((0, 0.0), (3, 1e-9), (3, -1e-9), (9, 0.0)):
            context.SetTime(step * period + jitter)
            np.testing.assert_array_equal(
                playback.GetOutputPort("y").Eval(context), x[min(step, 4)])
        with self.assertRaisesRegex(ValueError, "'y' is not sampled"):
            Playback({"y": (t[[0, 1, 3]], x[:3])}, period=period)

    def test_a_shard_has_the_frozen_areas_and_logs_their_outputs(self):
        scenario = load_scenario([str(TINY)], overrides=self.SCENARIO)
        learned = untrained(scenario)
        schedule = phase_schedule(scenario, "association")
        first, other = babbling_shards(scenario, 2, phase="association")
        mns = BuildMnsDiagram(scenario=scenario, schedule=schedule,
                              phase="association", learned=learned,
                              shard=other)
        self.assertEqual((mns.pf, mns.stsa, mns.aip, mns.f5),
                         (None,) * 4)
        self.assertEqual(list(mns.stsp), ["v1", "v1_moving"])
        self.assertLessEqual({"stsp_v1.slow_features",
                              "stsp_v1.last_segment",
                              "stsp_v1_moving.slow_features"},
                             set(mns.loggers))
        mine = BuildMnsDiagram(scenario=scenario, schedule=schedule,
                               phase="association", learned=learned,
                               shard=first)
        self.assertIn("f5.motor_segment", mine.loggers)

    def test_sharded_association_learns_what_one_process_does(self):
        scenario = load_scenario([str(TINY)], overrides=self.SCENARIO)
        _, babbled, _ = experiment.run_babbling(scenario=scenario)
        learned = Learned(stsp=babbled.stsp, f5=babbled.f5.repertoire)
        _, one, walls_one, replay_one = experiment.run_association(
            scenario=scenario, learned=learned)
        with shards.engine(workers=2) as client:
            _, many, walls, replay_s = experiment.run_association(
                scenario=scenario, learned=learned, client=client)
        self.assertEqual((len(walls_one), len(walls)), (1, 2))
        self.assertIsNone(replay_one)
        self.assertGreater(replay_s, 0)
        self.assertGreater(one.report["stsa"]["pairs_learned"], 0)
        self.assertEqual(many.report, one.report)
        self.assertEqual(list(many.logs), list(one.logs))
        for name, (t, x) in one.logs.items():
            np.testing.assert_array_equal(many.logs[name][0], t, err_msg=name)
            np.testing.assert_array_equal(many.logs[name][1], x, err_msg=name)
        self.assertEqual(many.stsa_units, one.stsa_units)
        # Every learned number alike: the memories pickle to the same
        # bytes.
        for area in ("pf", "stsa", "aip", "f5"):
            self.assertEqual(pickle.dumps(getattr(many, area)),
                             pickle.dumps(getattr(one, area)), area)


def _worker_settings():
    return (os.environ.get("MALLOC_TRIM_THRESHOLD_"),
            os.environ.get("OMP_NUM_THREADS"),
            dask.config.get("distributed.worker.profile.enabled"))


def _started(name, seconds):
    import time
    start = time.monotonic()
    time.sleep(seconds)
    return name, start


def _sweep_segments():
    rng = np.random.default_rng(3)
    t = np.linspace(0.0, 1.0, 30)[:, None]
    return [np.sin(np.pi * t * rng.uniform(0.5, 1.5, 12)) * a
            for a in rng.uniform(0.3, 1.0, 8)]


class TestBeside(unittest.TestCase):
    """Work only the report reads, done beside the phases."""

    def test_queued_behind_the_shards(self):
        # The worker busy with a shard, the work beside it is queued, and
        # the shards submitted after it go first, but for what the worker
        # already holds (at equal priority, after all of it).
        with dask_client(workers=1) as client:
            beside = shards.Beside(client)
            running = client.submit(_started, "shard", 1.0, pure=False)
            side = [beside.submit(_started, f"beside {i}", 0.05)
                    for i in range(6)]
            beside.flush()
            after = [client.submit(_started, f"next shard {i}", 0.05,
                                   pure=False) for i in range(2)]
            starts = dict([*(f.result() for f in [running, *after]),
                           *(later.result() for later in side)])
        nexts = [starts[f"next shard {i}"] for i in range(2)]
        besides = [starts[f"beside {i}"] for i in range(6)]
        self.assertLess(starts["shard"], min(nexts))
        self.assertLess(min(nexts), min(besides))
        self.assertLess(max(nexts), max(besides))

    def test_the_same_on_the_cluster_as_here(self):
        from mns_drake.outputs.scoring.motor import vigilance_point
        config = Scenario().f5
        segments = _sweep_segments()
        here = shards.Beside(None).submit(vigilance_point, config, 0.8,
                                          segments)
        with dask_client(workers=1) as client:
            beside = shards.Beside(client)
            there = beside.submit(vigilance_point, config, 0.8, segments)
            # Never queued (no shard came after it): done here.
            unqueued = shards.Beside(client).submit(
                vigilance_point, config, 0.8, segments)
            beside.flush()
            self.assertIsNotNone(there.future)
            self.assertEqual(there.result(), here.result())
            self.assertEqual(unqueued.result(), here.result())
        self.assertGreater(here.result()["nodes"], 0)


class TestLocalCluster(unittest.TestCase):
    def test_workers_neither_profile_nor_trim_the_heap(self):
        # Either cost a recall shard half its time again (measured:
        # 86 -> 130 s), so the shards must not have them.
        with dask_client(workers=1) as client:
            settings = list(client.run(_worker_settings).values())
        self.assertEqual(settings, [(None, "1", False)])


if __name__ == "__main__":
    unittest.main()
