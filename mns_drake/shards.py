"""The recall phase split over worker processes, on the Dask engine of
the sweeps (``sweeps/cluster.py``).

Given the saved model, the views and noisy streams of the recall phase do
not depend on each other: a view's STSp, its STSa stream and AIP's answer
read nothing of another view's. So each worker simulates a shard
(``build.RecallShard``): the recall diagram with the same plant and
partner, the self view with its STSp, PF and F5 (F5's imitation moves the
observer, whom other cameras may see, so every shard has it), and a share
of the other perspectives and noisy streams. Rendering and every area are
deterministic functions of the plant's state and their inputs, so the
merged ``RecallData`` and signals are those of the single process and so
is the report, but for its timing (``tests/test_shards.py``). The first
shard records the Meshcat replay.
"""

from __future__ import annotations

import dataclasses
import time
import traceback

from mns_drake.build import RecallShard
from mns_drake.scoring.recall import RecallData


def recall_shards(scenario, n: int) -> list[RecallShard]:
    """``n`` shards (fewer if there is less to share) of the recall phase
    of ``scenario``: its perspectives, then its noisy streams, dealt in
    turn."""
    units = [("view", p.name) for p in scenario.perspectives] + [
        ("noise", name) for name in scenario.noise_streams()]
    n = max(1, min(n, len(units)))
    shares = [{"view": [], "noise": []} for _ in range(n)]
    for i, (kind, name) in enumerate(units):
        shares[i % n][kind].append(name)
    return [RecallShard(views=tuple(s["view"]), noise=tuple(s["noise"]))
            for s in shares]


def simulate_shard(model_path: str, scenario_yaml: str, shard: RecallShard,
                   plugins=(), record: bool = False) -> dict:
    """Simulates one shard of the recall phase (on a worker, after
    importing ``plugins``): its ``RecallData``, logged signals and, with
    ``record``, the Meshcat replay; or the one-line error it failed
    with."""
    from mns_drake.blocks import load_plugins
    from mns_drake.build import BuildMnsDiagram
    from mns_drake.experiment import load_learned, recall_scenario
    from mns_drake.scenario import load_scenario
    from mns_drake.scoring.recall import recall_data
    from mns_drake.simulation import make_meshcat, phase_schedule, simulate

    t0 = time.perf_counter()
    try:
        load_plugins(plugins)
        learned, _, _ = load_learned(model_path)
        scenario = recall_scenario(load_scenario(
            extra=[("the run's scenario", scenario_yaml)]), learned)
        meshcat = make_meshcat() if record else None
        mns = BuildMnsDiagram(scenario=scenario,
                              schedule=phase_schedule(scenario, "recall"),
                              phase="recall", learned=learned,
                              meshcat=meshcat, shard=shard)
        context, _ = simulate(mns)
        return {"ok": True, "data": recall_data(mns, context, scenario),
                "signals": {name: mns.log(context, name)
                            for name in mns.loggers},
                "recording": meshcat.StaticHtml() if record else None,
                "wall_s": time.perf_counter() - t0}
    except Exception as e:          # noqa: BLE001 - reported, not raised
        line = str(e).splitlines()[0] if str(e) else type(e).__name__
        return {"ok": False, "error": f"{type(e).__name__}: {line}",
                "traceback": traceback.format_exc()}


def merge(parts: list[RecallData], views: list) -> RecallData:
    """One ``RecallData`` from the shards' (in shard order), its views in
    the order ``views`` (the single process's cameras)."""
    first = parts[0]

    def union(field):
        merged = {}
        for part in parts:
            for key, value in (getattr(part, field) or {}).items():
                merged.setdefault(key, value)
        return merged

    stsa = first.stsa_recalls is not None
    return dataclasses.replace(
        first, views=list(views), pf_recalls=union("pf_recalls"),
        stsa_recalls=union("stsa_recalls") if stsa else None,
        aip_classes=union("aip_classes") if stsa else None,
        segments=union("segments"))


def merge_signals(parts: list[dict], names: list) -> dict:
    """Signal name -> (t, x) of every shard (the self view's, which every
    shard logs alike, from the first), in the order ``names`` (the single
    process's loggers)."""
    merged = {}
    for part in parts:
        for name, value in part.items():
            merged.setdefault(name, value)
    return {name: merged[name] for name in names}


def run_sharded_recall(*, model_path, scenario_yaml: str, shards,
                       workers: int | None = None,
                       scheduler: str | None = None, plugins=()):
    """Simulates ``shards`` on a local cluster of ``workers`` (or on
    ``scheduler``); returns their results in shard order. Raises
    ``RuntimeError`` with a shard's error if one fails."""
    from mns_drake.sweeps.cluster import dask_client, map_tasks
    from mns_drake.sweeps.runs import plugin_paths

    plugins = plugin_paths(plugins)
    results = [None] * len(shards)
    with dask_client(workers=workers, scheduler=scheduler) as client:
        jobs = [(str(model_path), scenario_yaml, shard, plugins, i == 0)
                for i, shard in enumerate(shards)]
        for i, result in map_tasks(client, simulate_shard, jobs,
                                   key_prefix="recall-shard"):
            if not result["ok"]:
                raise RuntimeError(f"recall shard {i} failed: "
                                   f"{result['error']}")
            results[i] = result
    return results
