"""``mns-drake sweep SWEEP.yaml --out DIR``: every variant at every seed as
a task on Dask, then the numbers over seeds.

Runs already complete in DIR for the same merged scenario are skipped
(``runs.PlannedRun.complete``); a run that fails is reported with its
one-line error and the others go on; Ctrl-C leaves every completed run in
place (a rerun picks up the rest).
"""

from __future__ import annotations

import time

import tqdm
from pydrake.common.yaml import yaml_dump_typed

from mns_drake.distributed.cluster import dask_client, map_tasks
from mns_drake.persistence import check_out_dir
from mns_drake.plugins.registry import plugin_paths
from mns_drake.sweeps.aggregate import aggregate, write_sweep
from mns_drake.sweeps.runs import (
    execute,
    plan_sweep,
    remove_partial,
)


def run_sweep(sweep, out_dir, *, workers: int | None = None,
              scheduler: str | None = None, progress: bool = False,
              plugins=(), on_submitted=None) -> dict:
    """Runs ``sweep`` into ``out_dir``; returns ``sweep.json``'s body with
    ``counts`` (runs done now, skipped as complete, failed) and the wall
    time. ``plugins``: modules every worker imports first (``--plugin``).
    ``on_submitted(client)`` is called once the tasks are on the cluster
    (the tests kill a worker there)."""
    # Absolute: workers (of a remote cluster too) write there.
    out_dir = check_out_dir(out_dir).resolve()
    t0 = time.perf_counter()
    remove_partial(out_dir)
    runs = plan_sweep(sweep, out_dir)
    results, todo = {}, []
    for i, run in enumerate(runs):
        if run.error is not None:
            results[i] = {"ok": False, "error": run.error}
        elif run.complete():
            results[i] = {"ok": True, "skipped": True}
        else:
            todo.append(i)
    if todo:
        with dask_client(workers=workers, scheduler=scheduler) as client:
            tasks = map_tasks(client, execute, [
                (str(runs[i].folder), runs[i].scenario_yaml, runs[i].digest,
                 plugin_paths(plugins)) for i in todo], key_prefix="mns-run")
            if on_submitted is not None:
                on_submitted(client)
            bar = tqdm.tqdm(total=len(todo), unit="run", desc="sweep",
                            disable=not progress)
            for k, result in tasks:
                results[todo[k]] = result
                bar.update(1)
            bar.close()
        # What a lost worker's run left half-written.
        remove_partial(out_dir)
    body = aggregate(runs, results)
    body["counts"] = {
        "runs": len(runs),
        "ran": sum(1 for i in todo if results[i].get("ok")),
        "skipped": sum(1 for r in results.values() if r.get("skipped")),
        "failed": sum(1 for r in results.values() if not r.get("ok"))}
    body["wall_s"] = time.perf_counter() - t0
    write_sweep(out_dir, yaml_dump_typed(sweep), body)
    return body

