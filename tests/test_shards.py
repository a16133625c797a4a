"""The recall phase in shards: how it is dealt, and what a shard builds.
(That a sharded run reports what one process does is in test_run.py:
its quick run is sharded over two workers, its recall command is not.)"""

import pathlib
import unittest

from mns_drake.build import BuildMnsDiagram, RecallShard, untrained
from mns_drake.scenario import Scenario, load_scenario
from mns_drake.shards import COST, recall_shards
from mns_drake.simulation import phase_schedule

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
        shard = RecallShard(views=(), noise=("v0_sp20_median3",))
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
        with self.assertRaisesRegex(ValueError, "recall phase"):
            BuildMnsDiagram(scenario=scenario, phase="babbling",
                            shard=shard,
                            schedule=phase_schedule(scenario, "babbling"))


if __name__ == "__main__":
    unittest.main()
