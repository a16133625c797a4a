"""A run's phases split over worker processes, on the Dask engine of the
sweeps (``distributed/cluster.py``).

Babbling: the observer's babbling depends on nothing learned, and a view's
STSp reads only its own cameras. So each worker simulates a shard
(``phase_types.Shard``) of the same plant and schedule with a share of the
trained perspectives (their fixed and moving cameras and STSp channels);
the first also has the self view's STSp and F5 (which learns from its
segments). The learned channels, F5 and the logs are put together into
one ``babbling.BabblingData`` (``merge_babbling``).

Association: the same shares of the cameras, STSp and F5 frozen; each
shard logs what the pathways read of them, and PF, STSa and AIP, which
learn from every view at once, then learn in one process from those logs
(``replay_association``, ``association.py``).

Recall: given the saved model, the views and noisy streams do not depend
on each other: a view's STSp, its STSa stream and AIP's answer read
nothing of another view's. Each shard is the recall diagram with the same
plant and partner, the self view with its STSp, PF and F5 (F5's imitation
moves the observer, whom other cameras may see, so every shard has it),
and a share of the other perspectives and noisy streams
(``recall_shards``).

What only the report reads (the F5 vigilance sweep, the significance
figures, what each camera can see) goes beside the phases (``Beside``):
tasks queued behind every shard, which fill the time a worker would
wait (a shard that ends before the other, the association's replay in
this process).

Rendering and every area are deterministic functions of the plant's state
and their inputs, so the merged data and signals are those of the single
process and so is the report, but for its timing (``tests/test_shards.py``,
``tests/test_run.py``). The first shard of a phase records the Meshcat
replay.
"""

from __future__ import annotations

import contextlib
import dataclasses
import time

import numpy as np

from mns_drake.diagram.build import BuildMnsDiagram, pathway_inputs
from mns_drake.diagram.phase_types import Replay, Shard
from mns_drake.distributed.tasks import failure
from mns_drake.outputs.scoring.recall import RecallData
from mns_drake.pipeline.association import AssociationData, association_data
from mns_drake.pipeline.babbling import BabblingData

# What a share of the recall phase costs, in rendered perspectives: a
# raw noisy stream renders nothing of its own, a denoised one also runs
# the switching median (bench/run_benchmarks.py measures them;
# docs/performance.md).
COST = {"view": 1.0, "noise": 0.5, "denoised": 2.0}
# The same of babbling, in fixed perspectives: one with a moving camera
# renders twice and learns a second, larger dictionary; the self view
# (with F5) is always the first shard's.
BABBLING_COST = {"view": 1.0, "moving": 3.0, "self_view": 1.5}


# Dask runs a queued task of higher priority first (0 is the default, a
# shard's): a shard waits for no work beside the phases but what its
# worker already holds (tests/test_shards.py).
BESIDE_PRIORITY = -1


class Beside:
    """Work a run's report needs and no later phase reads, done beside
    the phases. With a Dask ``client``, each ``submit`` is a task queued
    (by ``flush``, which ``run_shards`` calls once its shards are
    submitted) behind every shard; without, it is done in this process
    when its result is asked for. Either way on one BLAS thread, so the
    results are the same."""

    def __init__(self, client=None):
        self._client = client
        self._queued = []

    def submit(self, function, *args) -> _Later:
        """``function(*args)``, later: its ``result()``."""
        later = _Later(function, args)
        if self._client is not None:
            self._queued.append(later)
        return later

    def flush(self) -> None:
        """Queues the work submitted so far on the cluster."""
        for later in self._queued:
            if later.done:
                continue
            later.future = self._client.submit(
                _on_one_blas_thread, later.function, *later.args,
                pure=False, priority=BESIDE_PRIORITY)
        self._queued = []


class _Later:
    def __init__(self, function, args):
        self.function, self.args = function, args
        self.future = None
        self.done = False

    def result(self):
        if not self.done:
            # Work not queued yet (no shard came after it) is done here.
            self._value = self.future.result() if self.future is not None \
                else _on_one_blas_thread(self.function, *self.args)
            self.done = True
            self.function = self.args = self.future = None
        return self._value


def _on_one_blas_thread(function, *args):
    from mns_drake.blas import single_threaded_blas
    with single_threaded_blas():
        return function(*args)


def _deal(units, n: int, first: float = 0.0) -> list[dict]:
    """Units (cost, kind, name) dealt over ``n`` shares, the costliest
    first, each to the share that costs least so far; the first share
    starts at ``first``."""
    shares = [{"cost": first if i == 0 else 0.0, "view": [], "noise": []}
              for i in range(n)]
    for cost, kind, name in sorted(units, key=lambda u: -u[0]):
        share = min(shares, key=lambda s: s["cost"])
        share["cost"] += cost
        share[kind].append(name)
    order = {name: i for i, (_, _, name) in enumerate(units)}
    for share in shares:
        for kind in ("view", "noise"):
            share[kind] = tuple(sorted(share[kind], key=order.get))
    return shares


def recall_shards(scenario, n: int) -> list[Shard]:
    """``n`` shards (fewer if there is less to share) of the recall phase
    of ``scenario``: its perspectives and noisy streams (``COST``)."""
    units = [(COST["view"], "view", p.name) for p in scenario.perspectives]
    for name, (density, median) in scenario.noise_streams().items():
        cost = COST["denoised"] if median and density > 0 else COST["noise"]
        units.append((cost, "noise", name))
    return [Shard(views=s["view"], noise=s["noise"])
            for s in _deal(units, max(1, min(n, len(units))))]


def babbling_shards(scenario, n: int, phase: str = "babbling"
                    ) -> list[Shard]:
    """``n`` shards (fewer if there is less to share) of the babbling (or
    association) phase of ``scenario``: its trained perspectives; the
    first has the self view (``BABBLING_COST``)."""
    moving = scenario.viewpoint_variety.active(phase)
    units = [(BABBLING_COST["moving" if moving and p.kind == "camera"
                            else "view"], "view", p.name)
             for p in scenario.perspectives if p.trained]
    # The self view is a share's worth too: one view, two shards.
    shares = _deal(units, max(1, min(n, len(units) + 1)),
                   first=BABBLING_COST["self_view"])
    return [Shard(views=s["view"], self_view=i == 0)
            for i, s in enumerate(shares)]


def simulate_shard(phase: str, scenario_yaml: str, shard: Shard, *,
                   model_path: str | None = None, learned=None, plugins=(),
                   record: bool = False) -> dict:
    """Simulates one shard of ``phase`` (on a worker, after importing
    ``plugins``; the association phase on what babbling ``learned``, the
    recall phase on the model at ``model_path``): its ``BabblingData``,
    or its logged signals (association: with what the pathways read, and
    F5; recall: with its ``RecallData`` and, with ``record``, the Meshcat
    replay); or the one-line error it failed with."""
    from mns_drake.outputs.scoring.recall import recall_data
    from mns_drake.pipeline.babbling import babbling_data, snapshot_times
    from mns_drake.pipeline.saved_model import load_learned, recall_scenario
    from mns_drake.pipeline.simulation import (
        make_meshcat,
        phase_schedule,
        simulate,
    )
    from mns_drake.plugins.registry import load_plugins
    from mns_drake.scenario import load_scenario

    t0 = time.perf_counter()
    try:
        load_plugins(plugins)
        scenario = load_scenario(extra=[("the run's scenario",
                                         scenario_yaml)])
        if phase == "recall":
            learned, _, _ = load_learned(model_path)
            scenario = recall_scenario(scenario, learned)
        meshcat = make_meshcat() if record else None
        schedule = phase_schedule(scenario, phase)
        mns = BuildMnsDiagram(scenario=scenario, schedule=schedule,
                              phase=phase, learned=learned,
                              meshcat=meshcat, shard=shard)
        if phase == "babbling":
            context, snapshots = simulate(
                mns, snapshot_times=snapshot_times(schedule))
            return {"ok": True, "wall_s": time.perf_counter() - t0,
                    "data": babbling_data(mns, context, snapshots, meshcat)}
        context, _ = simulate(mns)
        if phase == "association":
            return {"ok": True, "wall_s": time.perf_counter() - t0,
                    "signals": mns.logs(context),
                    "inputs": list(pathway_inputs(mns.stsp, mns.f5)),
                    "share_columns": list(mns.share_columns),
                    "f5": None if mns.f5 is None else mns.f5.state(
                        mns.f5.GetMyContextFromRoot(context)).repertoire}
        return {"ok": True, "data": recall_data(mns, context, scenario),
                "signals": mns.logs(context),
                "share_columns": list(mns.share_columns),
                "recording": meshcat.StaticHtml() if record else None,
                "wall_s": time.perf_counter() - t0}
    except Exception as e:          # noqa: BLE001 - reported, not raised
        return failure(e)


def merge_recall(parts: list[RecallData], views: list) -> RecallData:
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
        segments=union("segments"), routes=union("routes"),
        behaviour_chains=union("behaviour_chains")
        if first.behaviour_chains is not None else None)


def merge_signals(parts: list[dict], names: list, part_columns: list,
                  columns: list) -> dict:
    """Signal name -> (t, x) of every shard (the plant's and the self
    view's, which shards log alike, from the first that has them), in the
    order ``names`` (the single process's loggers). The foreground share
    has a column per camera of its shard (``part_columns``): they are put
    together in the order ``columns``."""
    merged = {}
    for part in parts:
        for name, value in part.items():
            merged.setdefault(name, value)
    share = "cameras.foreground_share"
    if share in merged:
        by_camera = {}
        for part, cameras in zip(parts, part_columns):
            if share not in part:
                continue            # an association replay's
            t, x = part[share]
            for i, camera in enumerate(cameras):
                by_camera.setdefault(camera, x[:, i])
        merged[share] = (merged[share][0],
                         np.column_stack([by_camera[c] for c in columns]))
    return {name: merged[name] for name in names}


def merge_babbling(parts: list[BabblingData], mns) -> BabblingData:
    """One ``BabblingData`` from the shards' (the first has the self
    view), in the order of ``mns``, the whole babbling diagram (built, not
    simulated): its views, loggers and foreground share columns."""
    stsp = {}
    for part in parts:
        stsp.update(part.stsp)
    snapshots = []
    for k, (t, _) in enumerate(parts[0].snapshots):
        images = {}
        for part in parts:
            for view, image in part.snapshots[k][1].items():
                images.setdefault(view, image)
        snapshots.append((t, {v: images[v] for v in mns.scene.cameras}))
    return BabblingData(
        stsp={v: stsp[v] for v in mns.stsp}, f5=parts[0].f5,
        logs=merge_signals([p.logs for p in parts], list(mns.loggers),
                           [p.share_columns for p in parts],
                           list(mns.share_columns)),
        snapshots=snapshots, share_columns=list(mns.share_columns),
        recording=parts[0].recording)


def replay_association(results: list[dict], mns, scenario, learned
                       ) -> AssociationData:
    """The association phase's ``AssociationData`` from its shards'
    results (the first has the self view): PF, STSa and AIP learn in this
    process from what the shards logged of STSp and F5
    (``phase_types.Replay``).
    ``mns`` is the whole association diagram (built, not simulated): its
    cameras, loggers and foreground share columns."""
    from mns_drake.pipeline.simulation import simulate

    recorded = {}
    for result in results:
        recorded.update({name: result["signals"][name]
                         for name in result["inputs"]})
    replay = BuildMnsDiagram(
        scenario=scenario, schedule=mns.schedule, phase="association",
        learned=learned, replay=Replay(views=tuple(mns.scene.cameras),
                                       signals=recorded,
                                       streams=tuple(mns.stsp)))
    context, _ = simulate(replay)
    logs = merge_signals(
        [r["signals"] for r in results]
        + [replay.logs(context)],
        list(mns.loggers), [r["share_columns"] for r in results] + [[]],
        list(mns.share_columns))
    return association_data(replay, context, f5=results[0]["f5"], logs=logs)


@contextlib.contextmanager
def engine(*, workers: int = 1, scheduler: str | None = None):
    """The Dask client a run's shards go to (``workers`` local processes,
    or the cluster at ``scheduler``), or None with one worker and no
    scheduler: then each phase is the one process's diagram."""
    if workers <= 1 and not scheduler:
        yield None
        return
    from mns_drake.distributed.cluster import dask_client
    with dask_client(workers=workers, scheduler=scheduler) as client:
        yield client


def n_shards(client) -> int:
    """How many shards a phase is cut into on ``client``: one a worker."""
    return max(1, len(client.scheduler_info()["workers"]))


def run_shards(client, phase: str, *, scenario_yaml: str, shards,
               model_path=None, learned=None, plugins=(),
               progress: bool = False, beside: Beside | None = None
               ) -> list[dict]:
    """Simulates ``shards`` of ``phase`` on ``client`` (the association
    phase on ``learned``, sent to every worker once); returns their
    results in shard order (with ``progress``, a bar on stderr counts the
    shards done). The work ``beside`` holds is queued behind them. Raises
    ``RuntimeError`` with a shard's error if one fails."""
    import tqdm

    from mns_drake.distributed.cluster import map_tasks
    from mns_drake.plugins.registry import plugin_paths

    plugins = plugin_paths(plugins)
    model_path = None if model_path is None else str(model_path)
    if learned is not None:
        learned = client.scatter(learned, broadcast=True)
    # The first shard records the Meshcat replay (association has none).
    jobs = [(phase, scenario_yaml, shard, model_path, learned, plugins,
             i == 0 and phase != "association")
            for i, shard in enumerate(shards)]
    completed = map_tasks(client, _simulate_job, jobs,
                          key_prefix=f"{phase}-shard")
    if beside is not None:
        beside.flush()
    results = [None] * len(shards)
    with tqdm.tqdm(total=len(shards), desc=phase, disable=not progress,
                   leave=False, bar_format="{desc}: {n}/{total} shards "
                   "done |{bar}|") as bar:
        for i, result in completed:
            if not result["ok"]:
                raise RuntimeError(f"{phase} shard {i} failed: "
                                   f"{result['error']}")
            results[i] = result
            bar.update(1)
    return results


def _simulate_job(phase, scenario_yaml, shard, model_path, learned, plugins,
                  record):
    # map_tasks passes positional arguments only.
    return simulate_shard(phase, scenario_yaml, shard, model_path=model_path,
                          learned=learned, plugins=plugins, record=record)
