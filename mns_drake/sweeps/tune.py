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

Resuming continues the study, not the sampler's random stream: a study
run in two sittings asks for other values than one run straight through.
"""

from __future__ import annotations

import json
import pathlib
import time
import warnings

import yaml

from mns_drake.persistence import check_out_dir, write_atomically
from mns_drake.sweeps.cluster import dask_client, map_tasks, worker_pids
from mns_drake.sweeps.runs import (
    execute, plan_run, plugin_paths, remove_partial)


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


def run_tune(tune, out_dir, *, trials: int | None = None,
             workers: int | None = None, scheduler: str | None = None,
             progress: bool = False, plugins=()) -> dict:
    """Runs (or resumes) the study of ``tune`` up to ``trials`` complete
    trials; returns ``tune.json``'s body."""
    import optuna
    import tqdm

    # Absolute: workers (of a remote cluster too) write there.
    out_dir = check_out_dir(out_dir).resolve()
    remove_partial(out_dir)
    t0 = time.perf_counter()
    wanted = trials or tune.trials
    study = open_study(tune, out_dir)
    distributions = _distributions(tune)
    sets = [("the tune file's set", tune.set)]
    left = wanted - len(_complete(study))
    if left > 0:
        with dask_client(workers=workers, scheduler=scheduler) as client:
            width = max(1, len(worker_pids(client)))
            failed_in_a_row = 0
            bar = tqdm.tqdm(total=left, unit="trial", desc="tune",
                            disable=not progress)
            while left > 0:
                asked = [study.ask(distributions)
                         for _ in range(min(width, left))]
                owner, runs = [], []
                for trial in asked:
                    text = yaml.safe_dump(overlay(trial.params))
                    for seed in tune.seeds:
                        run = plan_run(
                            out_dir / "trials" / f"{trial.number:04d}"
                            / f"seed_{seed}", variant=str(trial.number),
                            seed=seed, scenarios=tune.scenarios,
                            sets=[*sets, (f"trial {trial.number}", text)])
                        runs.append(run)
                        owner.append(trial)
                results = {}
                planned = [i for i, r in enumerate(runs) if r.error is None]
                for i, r in enumerate(runs):
                    if r.error is not None:
                        results[i] = {"ok": False, "error": r.error}
                tasks = map_tasks(client, execute, [
                    (str(runs[i].folder), runs[i].scenario_yaml,
                     runs[i].digest, plugin_paths(plugins))
                    for i in planned], key_prefix="mns-trial")
                for k, result in tasks:
                    results[planned[k]] = result
                for trial in asked:
                    mine = [i for i, t in enumerate(owner) if t is trial]
                    error = next((results[i]["error"] for i in mine
                                  if not results[i].get("ok")), None)
                    if error is None:
                        reports = [json.loads((runs[i].folder / "report.json")
                                              .read_text()) for i in mine]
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
    body = _summary(study, tune, out_dir)
    body["wall_s"] = time.perf_counter() - t0
    write_atomically(out_dir / "tune.json",
                     json.dumps(body, indent=1).encode())
    return body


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
