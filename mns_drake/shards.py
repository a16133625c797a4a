"""The recall phase split over worker processes, on the Dask engine of
the sweeps (``sweeps/cluster.py``).

Given the saved model, the views and noisy streams of the recall phase do
not depend on each other: a view's STSp, its STSa stream and AIP's answer
read nothing of another view's. So each worker simulates a shard
(``build.RecallShard``): the recall diagram with the same plant and
partner, the self view with its STSp, PF and F5 (F5's imitation moves the
observer, whom other cameras may see, so every shard has it), and a share
of the other perspectives and noisy streams (``recall_shards``).
Rendering and every area are deterministic functions of the plant's
state and their inputs, so the merged ``RecallData`` and signals are
those of the single process and so is the report, but for its timing
(``tests/test_shards.py``). The first shard records the Meshcat replay.
"""

from __future__ import annotations

import dataclasses
import time
import traceback

import numpy as np

from mns_drake.build import RecallShard
from mns_drake.scoring.recall import RecallData


# What a share of the recall phase costs, in rendered perspectives (the
# default run, seed 0, two shards: 7.9 s a perspective, 3.9 s a raw noisy
# stream, 22 s a denoised one, whose switching median dominates; every
# shard also pays 34 s for the plant, the partner and the self view).
COST = {"view": 1.0, "noise": 0.5, "denoised": 3.0}


def recall_shards(scenario, n: int) -> list[RecallShard]:
    """``n`` shards (fewer if there is less to share) of the recall phase
    of ``scenario``: its perspectives and noisy streams, the costliest
    first, each to the shard that costs least so far (``COST``)."""
    units = [(COST["view"], "view", p.name) for p in scenario.perspectives]
    for name, (density, median) in scenario.noise_streams().items():
        cost = COST["denoised"] if median and density > 0 else COST["noise"]
        units.append((cost, "noise", name))
    n = max(1, min(n, len(units)))
    shares = [{"cost": 0.0, "view": [], "noise": []} for _ in range(n)]
    for cost, kind, name in sorted(units, key=lambda u: -u[0]):
        share = min(shares, key=lambda s: s["cost"])
        share["cost"] += cost
        share[kind].append(name)
    order = {name: i for i, (_, _, name) in enumerate(units)}
    return [RecallShard(views=tuple(sorted(s["view"], key=order.get)),
                        noise=tuple(sorted(s["noise"], key=order.get)))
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


def merge_signals(parts: list[dict], names: list, part_views: list,
                  views: list) -> dict:
    """Signal name -> (t, x) of every shard (the self view's, which every
    shard logs alike, from the first), in the order ``names`` (the single
    process's loggers). The foreground share has a column per camera of
    its shard (``part_views``): its columns are put together in the order
    ``views``."""
    merged = {}
    for part in parts:
        for name, value in part.items():
            merged.setdefault(name, value)
    share = "cameras.foreground_share"
    if share in merged:
        columns = {}
        for part, cameras in zip(parts, part_views):
            t, x = part[share]
            for i, view in enumerate(cameras):
                columns.setdefault(view, x[:, i])
        merged[share] = (merged[share][0],
                         np.column_stack([columns[v] for v in views]))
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
