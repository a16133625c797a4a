"""A sweep's runs: each (variant, seed) a whole ``mns-drake run`` in its
own folder.

A run's scenario is merged where the sweep is planned (so a bad overlay is
that run's error, reported, and never reaches a worker) and handed to the
worker as the YAML of the whole merged scenario. The worker runs it into a
hidden folder beside its own and renames that into place when it is
complete, with the scenario's digest in ``scenario.sha256``: a folder
holding a report and the digest of the same merged scenario is complete,
and a rerun of the sweep skips it. Anything else (a run killed midway) is
run again.
"""

from __future__ import annotations

import dataclasses
import hashlib
import pathlib
import shutil

from pydrake.common.yaml import yaml_dump_typed

from mns_drake.distributed.tasks import failure
from mns_drake.scenario import ScenarioError, load_scenario

DIGEST_FILE = "scenario.sha256"


@dataclasses.dataclass
class PlannedRun:
    """One run of a sweep: where it goes and what it runs (or why not)."""
    variant: str
    seed: int
    folder: pathlib.Path
    scenario_yaml: str = ""
    digest: str = ""
    error: str | None = None

    def complete(self) -> bool:
        """Whether the folder already holds this run, whole."""
        digest = self.folder / DIGEST_FILE
        return (self.error is None and digest.is_file()
                and (self.folder / "report.json").is_file()
                and digest.read_text().strip() == self.digest)


def merged_scenario(scenarios, overlays=(), sets=(), seed: int = 0):
    """The scenario of files ``scenarios`` then ``overlays``, then each
    (what, YAML text) of ``sets``, at ``seed``."""
    return load_scenario(
        [*scenarios, *overlays],
        extra=[*((what, text) for what, text in sets if text.strip()),
               ("the sweep's seed", f"{{random_seed: {int(seed)}}}")])


def plan_run(folder, *, variant: str, seed: int, scenarios, overlays=(),
             sets=()) -> PlannedRun:
    run = PlannedRun(variant, seed, pathlib.Path(folder))
    try:
        scenario = merged_scenario(scenarios, overlays, sets, seed)
    except ScenarioError as e:
        run.error = str(e)
        return run
    run.scenario_yaml = yaml_dump_typed(scenario)
    run.digest = hashlib.sha256(run.scenario_yaml.encode()).hexdigest()
    return run


def plan_sweep(sweep, out_dir) -> list[PlannedRun]:
    """Every (variant, seed) of ``sweep``, in order, under ``out_dir``."""
    out_dir = pathlib.Path(out_dir)
    return [plan_run(out_dir / "runs" / v.name / f"seed_{seed}",
                     variant=v.name, seed=seed, scenarios=sweep.scenarios,
                     overlays=v.overlays,
                     sets=[("the sweep's set", sweep.set),
                           (f"variant '{v.name}''s set", v.set)])
            for v in sweep.variants for seed in sweep.seeds]


def remove_partial(out_dir) -> None:
    """Removes what runs killed midway left (their hidden folders), a
    sweep's (runs/) and a tune's (trials/)."""
    for partial in pathlib.Path(out_dir).glob("**/.*.partial-*"):
        shutil.rmtree(partial, ignore_errors=True)


def execute(folder: str, scenario_yaml: str, digest: str,
            plugins=()) -> dict:
    """Runs one whole run into ``folder`` (on a worker, after importing
    the ``plugins``): returns its timing, or the one-line error it failed
    with."""
    from mns_drake.pipeline import experiment
    from mns_drake.plugins.registry import load_plugins

    folder = pathlib.Path(folder)
    try:
        load_plugins(plugins)
        scenario = load_scenario(extra=[("the run's scenario",
                                         scenario_yaml)])
        # The folder is replaced whole when the run is; the digest, last,
        # marks it complete for the sweep (without it, it runs again).
        report = experiment.run(scenario=scenario, out_dir=folder)
        (folder / DIGEST_FILE).write_text(digest + "\n")
        return {"ok": True, "wall_s": report["timing"]["wall_s"]}
    except Exception as e:     # noqa: BLE001 - reported, not raised
        return failure(e)
