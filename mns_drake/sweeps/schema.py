"""The sweep file and the tune file: dataclasses loaded like a scenario
(``scenario.loading.load_typed``: unknown fields named with the nearest,
wrong types named with the type wanted), then checked for range.

(No ``from __future__ import annotations``: ``yaml_load_typed`` reads the
field types.)
"""

import dataclasses
import glob
import pathlib
import typing

from mns_drake.scenario import Scenario, ScenarioError
from mns_drake.scenario.errors import finite
from mns_drake.scenario.loading import (
    load_typed,
    read_text_file,
    schema_fields,
)


@dataclasses.dataclass
class Variant:
    """One column of a sweep: scenario files laid over the sweep's, then
    YAML text laid over those."""
    name: str = "full"
    overlays: typing.List[str] = dataclasses.field(default_factory=list)
    set: str = ""


@dataclasses.dataclass
class Sweep:
    """Every variant at every seed, each a whole run."""
    # Scenario files laid first, in order (paths from the current folder).
    scenarios: typing.List[str] = dataclasses.field(default_factory=list)
    # YAML text laid over every run's scenario.
    set: str = ""
    variants: typing.List[Variant] = dataclasses.field(
        default_factory=lambda: [Variant()])
    seeds: typing.List[int] = dataclasses.field(default_factory=lambda: [0])


@dataclasses.dataclass
class Parameter:
    """A scenario field Optuna chooses, within [low, high]."""
    field: str = "stsp.tau"
    low: float = 0.0
    high: float = 1.0
    # Sampled on a log scale (low > 0), or as an integer.
    log: bool = False
    integer: bool = False


@dataclasses.dataclass
class Term:
    """A number of report.json (a dotted path), times its weight."""
    path: str = "recall.overall_pct"
    weight: float = 1.0


@dataclasses.dataclass
class Tune:
    """Optuna over ``parameters``: each trial runs the scenario at every
    seed; its value is the weighted sum of the ``objective`` terms,
    averaged over the seeds. With ``replay``, each trial instead decides
    the recall of saved runs again (``mns-drake replay``) and its value is
    the objective of their recall pooled (every view's counts summed over
    the runs)."""
    scenarios: typing.List[str] = dataclasses.field(default_factory=list)
    set: str = ""
    seeds: typing.List[int] = dataclasses.field(default_factory=lambda: [0])
    # Saved run folders (glob patterns; 'mns-drake run' or a sweep's
    # runs) whose recall each trial replays with its values, seconds a
    # run; only pf's and stsa's recall fields may then be tuned, and
    # scenarios and seeds are not read.
    replay: typing.List[str] = dataclasses.field(default_factory=list)
    # More saved runs, kept out of the tuning: the best trial's values and
    # the tune file's own (its set over each run's scenario) are replayed
    # on them once the study ends.
    held_out: typing.List[str] = dataclasses.field(default_factory=list)
    parameters: typing.List[Parameter] = dataclasses.field(
        default_factory=list)
    objective: typing.List[Term] = dataclasses.field(
        default_factory=lambda: [Term()])
    direction: str = "maximize"
    # Trials in all (a rerun resumes the study up to this many).
    trials: int = 20
    # The TPE sampler's seed.
    sampler_seed: int = 0


def _require(ok: bool, where: str, field: str, value, allowed: str):
    if not ok:
        raise ScenarioError(f"{where}: field '{field}' = {value!r} is out "
                            f"of range (allowed: {allowed})")


def _check_seeds(seeds, where):
    _require(len(seeds) > 0 and all(0 <= s < 2**32 for s in seeds)
             and len(set(seeds)) == len(seeds), where, "seeds", seeds,
             "distinct integers in [0, 2^32), at least one")


def scenario_field(path: str):
    """The type of the scenario field at dotted ``path`` (``stsp.tau``),
    or None if there is no such plain field."""
    schema = Scenario
    for part in path.split("."):
        fields = schema_fields(schema)
        if fields is None or part not in fields:
            return None
        schema = fields[part]
    return schema


def load_sweep(path) -> Sweep:
    where = f"sweep file '{path}'"
    sweep = load_typed(Sweep, read_text_file(str(path), kind="sweep"),
                       where, kind="sweep")
    _require(len(sweep.variants) > 0, where, "variants", sweep.variants,
             "at least one")
    names = [v.name for v in sweep.variants]
    for i, name in enumerate(names):
        _require(name.isidentifier() and name not in names[:i], where,
                 f"variants[{i}].name", name,
                 "a unique name of letters, digits and _")
    _check_seeds(sweep.seeds, where)
    return sweep


def run_folders(patterns, where: str, field: str) -> list:
    """The run folders (holding report.json) the glob ``patterns`` name,
    sorted, each once; a pattern naming none is refused."""
    folders = []
    for i, pattern in enumerate(patterns):
        found = sorted(pathlib.Path(p) for p in glob.glob(pattern)
                       if (pathlib.Path(p) / "report.json").is_file())
        _require(bool(found), where, f"{field}[{i}]", pattern,
                 "a pattern naming run folders (with report.json)")
        folders += [f for f in found if f not in folders]
    return folders


def replay_runs(tune, where: str) -> tuple[list, list]:
    """The run folders a replay tune's ``replay`` and ``held_out`` name
    (``run_folders``), absolute; a held-out run that is also tuned on is
    refused. Checked when the tune starts, not when its file loads: the
    runs are another command's output."""
    tuned = [f.resolve() for f in run_folders(tune.replay, where,
                                              "replay")]
    held = [f.resolve() for f in run_folders(tune.held_out, where,
                                             "held_out")]
    both = [str(f) for f in held if f in tuned]
    _require(not both, where, "held_out", both[:1],
             "runs that are not also in replay")
    return tuned, held


def load_tune(path) -> Tune:
    where = f"tune file '{path}'"
    tune = load_typed(Tune, read_text_file(str(path), kind="tune"), where,
                      kind="tune")
    _check_seeds(tune.seeds, where)
    if tune.replay:
        _require(not tune.scenarios, where, "scenarios", tune.scenarios,
                 "none with replay (the runs' own scenarios are replayed)")
        for i, p in enumerate(tune.parameters):
            _require(p.field.split(".")[0] in ("pf", "stsa"), where,
                     f"parameters[{i}].field", p.field,
                     "a pf or stsa field with replay (a replay decides "
                     "the recall again from the logged frames)")
    else:
        _require(not tune.held_out, where, "held_out", tune.held_out,
                 "only with replay")
    _require(len(tune.parameters) > 0, where, "parameters", [],
             "at least one")
    for i, p in enumerate(tune.parameters):
        kind = scenario_field(p.field)
        _require(kind in (int, float), where, f"parameters[{i}].field",
                 p.field, "a number field of the scenario, e.g. stsp.tau")
        _require(finite(p.low) and finite(p.high) and p.low < p.high,
                 where, f"parameters[{i}].high", p.high,
                 f"> low ({p.low})")
        _require(not p.log or p.low > 0, where, f"parameters[{i}].low",
                 p.low, "> 0 on a log scale")
        _require(kind is float or p.integer, where,
                 f"parameters[{i}].integer", p.integer,
                 f"true: {p.field} is an integer field")
    _require(len(tune.objective) > 0, where, "objective", [],
             "at least one term")
    _require(tune.direction in ("maximize", "minimize"), where,
             "direction", tune.direction, "maximize | minimize")
    _require(1 <= tune.trials <= 10_000, where, "trials", tune.trials,
             "1..10000")
    return tune
