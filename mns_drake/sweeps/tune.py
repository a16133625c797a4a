"""``mns-drake tune TUNE.yaml --out DIR``: Optuna over scenario fields.

A seeded TPE sampler asks for as many trials at once as the cluster has
workers; each trial is the tune file's scenario with the trial's values
laid over it, run at every seed as tasks on Dask (``runs.execute``, into
``DIR/trials/NNNN/seed_S``); its value is the weighted sum of the
objective's report numbers, averaged over the seeds. A trial with a
failed run is told failed. The study lives in ``DIR/study.journal``
(Optuna's journal file storage): a rerun resumes it up to ``trials``
complete trials. Writes ``best.yaml`` (the best trial's values as a
scenario overlay), ``tune.json`` and ``figures/optimization_history.png``,
``figures/param_importances.png``.

With ``replay`` (saved run folders), a trial replays each run's recall
with its values instead (``mns-drake replay``: PF's and STSa's decisions
made again on the logged streams, seconds a run), and its value is the
objective of the runs' recall pooled: every view's counts summed over the
runs (``scoring.recall.pooled_rows``) and Table 2's totals of the sums,
so ``recall.open_set.rejected_pct`` is the share over every open-set run.
Each trial's pooled rows are kept in ``DIR/trials/NNNN/replay.json``.
Before the study the tune file's own values (its ``set`` over each run's
scenario) are replayed on the same runs (``tune.json``'s ``baseline``);
after it, the best trial's and the baseline's on ``held_out`` runs
(``held_out``): values chosen on some seeds, read on others.

Resuming continues the study, not the sampler's random stream: a study
run in two sittings asks for other values than one run straight through.
"""

from __future__ import annotations

import json
import pathlib
import time
import uuid
import warnings

import yaml

from mns_drake.distributed.cluster import dask_client, map_tasks, worker_pids
from mns_drake.distributed.tasks import failure
from mns_drake.outputs.scoring.recall import pooled_rows, recall_summary
from mns_drake.persistence import check_out_dir, write_atomically
from mns_drake.plugins.registry import plugin_paths
from mns_drake.scenario import ScenarioError
from mns_drake.sweeps.runs import (
    execute,
    plan_run,
    remove_partial,
)
from mns_drake.sweeps.schema import replay_runs


def overlay(params: dict) -> dict:
    """Dotted field -> value as a nested scenario overlay."""
    tree = {}
    for field, value in params.items():
        *parents, leaf = field.split(".")
        node = tree
        for part in parents:
            node = node.setdefault(part, {})
        node[leaf] = value
    return tree


class ObjectiveError(ValueError):
    """An objective term that names no number of the report."""


def report_value(report: dict, path: str) -> float:
    """The number at dotted ``path`` of a report (``recall.overall_pct``,
    ``segmentation.per_view.v0.boundary_f1``)."""
    node = report
    for part in path.split("."):
        if not isinstance(node, dict) or part not in node:
            raise ObjectiveError(f"objective path '{path}': report.json "
                                 f"has no '{part}' there")
        node = node[part]
    if not isinstance(node, (int, float)) or isinstance(node, bool):
        raise ObjectiveError(f"objective path '{path}' is not a number "
                             f"({node!r})")
    return float(node)


def objective_value(tune, reports) -> float:
    """The weighted sum of the objective's terms, averaged over runs."""
    values = [sum(term.weight * report_value(r, term.path)
                  for term in tune.objective) for r in reports]
    return sum(values) / len(values)


def _distributions(tune):
    import optuna

    return {p.field: (optuna.distributions.IntDistribution(
        int(p.low), int(p.high), log=p.log) if p.integer else
        optuna.distributions.FloatDistribution(p.low, p.high, log=p.log))
        for p in tune.parameters}


def open_study(tune, out_dir):
    import optuna
    from optuna.storages import JournalStorage
    from optuna.storages.journal import JournalFileBackend

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    storage = JournalStorage(JournalFileBackend(
        str(pathlib.Path(out_dir) / "study.journal")))
    study = optuna.create_study(
        study_name="tune", storage=storage, direction=tune.direction,
        sampler=optuna.samplers.TPESampler(seed=tune.sampler_seed),
        load_if_exists=True)
    # Trials left running by an interrupted sitting never finish.
    for trial in study.get_trials(deepcopy=False):
        if trial.state == optuna.trial.TrialState.RUNNING:
            study.tell(trial.number, state=optuna.trial.TrialState.FAIL)
    return study


def _complete(study):
    import optuna
    return [t for t in study.get_trials(deepcopy=False)
            if t.state == optuna.trial.TrialState.COMPLETE]


def _batch_key(prefix: str) -> str:
    # A key of its own for each batch: the last batch's futures are
    # cancelled as the next is submitted, and a cancel that reaches the
    # scheduler late would cancel a new task of the same key.
    return f"{prefix}-{uuid.uuid4().hex[:8]}"


def replay_task(run_dir: str, tune_set: str, trial: str,
                plugins=()) -> dict:
    """One saved run's recall replayed (on a worker) under the tune file's
    set and a trial's values: its per-view rows, or the one-line error."""
    from mns_drake.pipeline.replay import replay_recall
    from mns_drake.plugins.registry import load_plugins

    try:
        load_plugins(plugins)
        result = replay_recall(run_dir, overrides=tune_set or None,
                               extra=[("the trial's values", trial)])
        return {"ok": True, "per_view": result["per_view"]}
    except Exception as e:     # noqa: BLE001 - reported, not raised
        return failure(e, where=f"{run_dir}: ")


def pooled_report(results) -> dict:
    """The report-shaped recall (``recall.per_view`` and Table 2's
    totals) of several runs' per-view rows, pooled."""
    per_view = pooled_rows([r["per_view"] for r in results])
    return {"recall": {"per_view": per_view, **recall_summary(per_view)}}


def _replayed(client, tune, runs, trials, plugins) -> list:
    """For each trial text of ``trials``: (pooled report, None), or (None,
    the first error) if a run's replay failed."""
    jobs = [(str(run), tune.set, text, plugin_paths(plugins))
            for text in trials for run in runs]
    results = [None] * len(jobs)
    for k, result in map_tasks(client, replay_task, jobs,
                               key_prefix=_batch_key("mns-replay")):
        results[k] = result
    out = []
    for i in range(len(trials)):
        mine = results[i * len(runs):(i + 1) * len(runs)]
        error = next((r["error"] for r in mine if not r.get("ok")), None)
        out.append((None, error) if error else (pooled_report(mine), None))
    return out


def _ran(client, tune, out_dir, asked, plugins) -> list:
    """Each asked trial's scenario run at every seed: (the reports, None),
    or (None, the first error)."""
    sets = [("the tune file's set", tune.set)]
    owner, runs = [], []
    for trial in asked:
        text = yaml.safe_dump(overlay(trial.params))
        for seed in tune.seeds:
            runs.append(plan_run(
                out_dir / "trials" / f"{trial.number:04d}" / f"seed_{seed}",
                variant=str(trial.number), seed=seed,
                scenarios=tune.scenarios,
                sets=[*sets, (f"trial {trial.number}", text)]))
            owner.append(trial)
    results = {i: {"ok": False, "error": r.error}
               for i, r in enumerate(runs) if r.error is not None}
    planned = [i for i, r in enumerate(runs) if r.error is None]
    tasks = map_tasks(client, execute, [
        (str(runs[i].folder), runs[i].scenario_yaml, runs[i].digest,
         plugin_paths(plugins)) for i in planned],
        key_prefix=_batch_key("mns-trial"))
    for k, result in tasks:
        results[planned[k]] = result
    out = []
    for trial in asked:
        mine = [i for i, t in enumerate(owner) if t is trial]
        error = next((results[i]["error"] for i in mine
                      if not results[i].get("ok")), None)
        out.append((None, error) if error else ([json.loads(
            (runs[i].folder / "report.json").read_text()) for i in mine],
            None))
    return out


def _study(study, tune, out_dir, left, replay, held_out, *, workers,
           scheduler, progress, plugins, where) -> dict:
    """Asks and tells ``left`` trials on a Dask cluster (a replay tune's
    baseline before them and held-out totals after); returns those
    totals for ``tune.json``."""
    import optuna
    import tqdm

    distributions = _distributions(tune)
    extra = {}
    with dask_client(workers=workers, scheduler=scheduler) as client:
        if replay:
            # The tune file's own values (the baseline), and every
            # parameter at its low end on one run: a field the replay
            # refuses is refused before any trial.
            low = yaml.safe_dump(overlay({p.field: p.low
                                          for p in tune.parameters}))
            (_, error), = _replayed(client, tune, replay[:1], [low],
                                    plugins)
            if error:
                raise ScenarioError(f"{where}: parameters: {error}")
            (baseline, error), = _replayed(client, tune, replay, ["{}"],
                                           plugins)
            if error:
                raise ScenarioError(f"{where}: {error}")
            extra["baseline"] = _totals(tune, baseline)
        width = max(1, len(worker_pids(client)))
        failed_in_a_row = 0
        bar = tqdm.tqdm(total=max(left, 0), unit="trial", desc="tune",
                        disable=not progress)
        while left > 0:
            asked = [study.ask(distributions)
                     for _ in range(min(width, left))]
            if replay:
                evaluated = _replayed(client, tune, replay, [
                    yaml.safe_dump(overlay(t.params)) for t in asked],
                    plugins)
            else:
                evaluated = _ran(client, tune, out_dir, asked, plugins)
            for trial, (reports, error) in zip(asked, evaluated):
                if error is None:
                    if replay:
                        folder = out_dir / "trials" / f"{trial.number:04d}"
                        folder.mkdir(parents=True, exist_ok=True)
                        write_atomically(folder / "replay.json", json.dumps(
                            reports, indent=1).encode())
                        reports = [reports]
                    # A path the reports lack is the tune file's error,
                    # not the trial's: raised.
                    study.tell(trial, objective_value(tune, reports))
                    left -= 1
                    failed_in_a_row = 0
                    bar.update(1)
                    continue
                trial.set_user_attr("error", error)
                study.tell(trial, state=optuna.trial.TrialState.FAIL)
                failed_in_a_row += 1
                if failed_in_a_row >= max(3, width):
                    bar.close()
                    raise RuntimeError(f"{failed_in_a_row} trials failed"
                                       f" in a row; the last: {error}")
        bar.close()
        remove_partial(out_dir)
        if held_out and _complete(study):
            best = yaml.safe_dump(overlay(study.best_trial.params))
            (base, e1), (tuned, e2) = _replayed(
                client, tune, held_out, ["{}", best], plugins)
            if e1 or e2:
                raise ScenarioError(f"{where}: held_out: {e1 or e2}")
            extra["held_out"] = {"runs": [str(r) for r in held_out],
                                 "baseline": _totals(tune, base),
                                 "best": _totals(tune, tuned)}
    return extra


def run_tune(tune, out_dir, *, trials: int | None = None,
             workers: int | None = None, scheduler: str | None = None,
             progress: bool = False, plugins=(),
             where: str = "tune file") -> dict:
    """Runs (or resumes) the study of ``tune`` up to ``trials`` complete
    trials; returns ``tune.json``'s body. ``where`` names the tune file in
    a replay tune's errors (its runs refusing its values)."""
    # Absolute: workers (of a remote cluster too) write there.
    out_dir = check_out_dir(out_dir).resolve()
    remove_partial(out_dir)
    t0 = time.perf_counter()
    wanted = trials or tune.trials
    study = open_study(tune, out_dir)
    replay, held_out = replay_runs(tune, where) if tune.replay \
        else ([], [])
    left = wanted - len(_complete(study))
    extra = {}
    if left > 0 or replay:
        # A replay tune's baseline and held-out totals are replayed on
        # every sitting; a run tune with nothing left needs no cluster.
        extra = _study(study, tune, out_dir, left, replay, held_out,
                       workers=workers, scheduler=scheduler,
                       progress=progress, plugins=plugins, where=where)
    body = _summary(study, tune, out_dir)
    body.update(extra)
    if replay:
        body["replay"] = [str(r) for r in replay]
    body["wall_s"] = time.perf_counter() - t0
    write_atomically(out_dir / "tune.json",
                     json.dumps(body, indent=1).encode())
    return body


def _totals(tune, report) -> dict:
    """A pooled replay's objective value, Table 2's totals and the
    per-view rows without their confusions."""
    recall = report["recall"]
    return {"value": objective_value(tune, [report]),
            "overall_pct": recall["overall_pct"],
            "never_trained": recall["never_trained"],
            "open_set": recall["open_set"],
            "per_view": {v: {k: x for k, x in row.items()
                             if k != "confusion"}
                         for v, row in recall["per_view"].items()}}


def _summary(study, tune, out_dir) -> dict:
    complete = _complete(study)
    best = study.best_trial if complete else None
    body = {"direction": tune.direction,
            "complete_trials": len(complete),
            "best_value": best.value if best else None,
            "best_params": best.params if best else None,
            "trials": [{"number": t.number, "state": t.state.name,
                        "value": t.value, "params": t.params,
                        "error": t.user_attrs.get("error")}
                       for t in study.get_trials(deepcopy=False)]}
    if best:
        write_atomically(out_dir / "best.yaml", (
            f"# The best of {len(complete)} trials (value {best.value:.6g}),"
            f" as an overlay:\n#   mns-drake run SCENARIO.yaml "
            f"{out_dir / 'best.yaml'}\n"
            + yaml.safe_dump(overlay(best.params))).encode())
        _figures(study, out_dir / "figures", len(complete))
    return body


def _figures(study, folder, n_complete: int) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from optuna.visualization import matplotlib as plots

    folder.mkdir(parents=True, exist_ok=True)
    with warnings.catch_warnings():
        # Optuna marks its matplotlib plots experimental.
        warnings.simplefilter("ignore")
        ax = plots.plot_optimization_history(study)
    ax.figure.savefig(folder / "optimization_history.png", dpi=110,
                      bbox_inches="tight")
    plt.close(ax.figure)
    if n_complete >= 2:
        try:
            with warnings.catch_warnings():
                # Few trials: Optuna warns the importances may be equal.
                warnings.simplefilter("ignore")
                ax = plots.plot_param_importances(study)
        except (ValueError, RuntimeError, ZeroDivisionError):
            # Importances need values that differ between trials.
            return
        ax.figure.savefig(folder / "param_importances.png", dpi=110,
                          bbox_inches="tight")
        plt.close(ax.figure)
