"""STSa's recall decided again on a run's logged streams: ``mns-drake
replay RUN_DIR [SCENARIO.yaml ...]``.

The recall phase logs what STSa reads from every view (``signals.npz``:
each view's slow features, its view-tolerant ones and the segments its
STSp found) and the run saves what was learned (``model.npz``). So STSa's
decisions, and AIP's answer to each, can be made again from them without
simulating anything: STSa and AIP are built from the model, fed the logged
streams (``VisualMemory.recall_logged``) and scored as the report scores
them (``scoring.recall``). With the run's own scenario the replay is the
report's recall, view by view and primitive by primitive
(``tests/test_run.py``); with other recall tests (the ``stsa`` fields, laid
over the run's scenario) it is what they would have recalled from the
same frames, in seconds where ``mns-drake recall`` simulates for minutes.
docs/view_invariance.md ("Replaying the recall") has what it was used for.

Only STSa's recall settings may differ from the run's scenario: anything
else (the cameras, the schedule, STSp) changes the frames themselves,
which only a new recall simulates.
"""

from __future__ import annotations

import json
import pathlib

import numpy as np
from pydrake.common.yaml import yaml_dump_typed

from mns_drake.areas.aip import AIP
from mns_drake.areas.stsa import STSa
from mns_drake.areas.visual_memory import recall_memory
from mns_drake.saved_model import check_fits, load_learned
from mns_drake.learning.tgar_am import FAILED
from mns_drake.persistence import ModelFileError, model_digest
from mns_drake.scenario import ScenarioError, load_scenario
from mns_drake.scoring.recall import recall_table
from mns_drake.scoring.truth import truth_of
from mns_drake.seen_through import feature_views, stsa_streams
from mns_drake.signals import load_signals
from mns_drake.simulation import phase_schedule


def _run_files(run_dir: pathlib.Path, model_path) -> tuple:
    report_path = run_dir / "report.json"
    if not report_path.is_file():
        raise ScenarioError(f"'{run_dir}' holds no report.json (not a run "
                            "folder of 'mns-drake run' or 'recall')")
    try:
        report = json.loads(report_path.read_text())
        # Both are read below: a report without them is not a run's.
        report["scenario"], report["recall"]["per_view"]
    except (ValueError, KeyError, TypeError) as e:
        raise ScenarioError(f"'{report_path}' is not a run's report "
                            f"({e})") from None
    if model_path is None:
        # A recall folder holds no model; its report names the one it read.
        model_path = run_dir / "model.npz"
        if not model_path.is_file() and "model" in report:
            model_path = report["model"]
    model_path = pathlib.Path(model_path)
    if not model_path.is_file():
        raise ModelFileError(
            f"'{model_path}' does not exist: give the model the run "
            "recalled with (--model)")
    # Another model would read the logged features with other classes.
    if "model_sha256" in report \
            and model_digest(model_path) != report["model_sha256"]:
        raise ModelFileError(
            f"'{model_path}' is not the model the run recalled with (its "
            f"SHA-256 is not the model_sha256 in '{report_path}')")
    try:
        signals, truth, fps = load_signals(run_dir / "signals.npz")
    except (FileNotFoundError, ValueError, OSError) as e:
        raise ScenarioError(f"'{run_dir / 'signals.npz'}': {e}") from None
    if "recall" not in signals:
        raise ScenarioError(f"'{run_dir / 'signals.npz'}' holds no recall "
                            "phase")
    return (report_path, report, model_path, signals["recall"],
            truth.get("recall", ()), fps)


def _top_level(scenario) -> dict:
    """Top-level field -> its YAML lines, of a scenario's typed dump."""
    blocks, key = {}, None
    for line in yaml_dump_typed(scenario).splitlines():
        if line and not line[0].isspace() and not line.startswith("-"):
            key = line.split(":", 1)[0]
        blocks.setdefault(key, []).append(line)
    return blocks


def _only_stsa_differs(ran, scenario) -> None:
    a, b = _top_level(ran), _top_level(scenario)
    for field in a.keys() | b.keys():
        if field != "stsa" and a.get(field) != b.get(field):
            raise ScenarioError(
                f"{field}: differs from the run's scenario; a replay "
                "decides the run's recall again from its logged frames, "
                "so only stsa's fields may change (run 'mns-drake recall' "
                "for anything else)")


def _logged(signals, name, run_dir):
    try:
        return signals[name]
    except KeyError:
        raise ScenarioError(
            f"'{run_dir / 'signals.npz'}' lacks recall/{name}: the run's "
            "log_signals must keep STSp's slow_features, "
            "tolerant_slow_features and last_segment") from None


def replay_recall(run_dir, scenarios=(), *, overrides: str | None = None,
                  model_path=None) -> dict:
    """STSa's and AIP's recall of every perspective of the run in
    ``run_dir`` decided again on its logged streams, under the run's
    scenario with ``scenarios`` and ``overrides`` laid over it (STSa's
    fields only). Returns {"per_view": view -> the report's per-view
    recall row (``scoring.recall``), "recalls": view -> each recall's
    frames, visual class, AIP's motor class (names; None: failed) and
    confidence, "run": view -> the run's own row}."""
    run_dir = pathlib.Path(run_dir)
    report_path, report, model_path, signals, logged_truth, fps = \
        _run_files(run_dir, model_path)
    base = (f"'{report_path}' (its scenario)", report["scenario"])
    ran = load_scenario(base=base)
    scenario = load_scenario(scenarios, overrides=overrides, base=base)
    _only_stsa_differs(ran, scenario)
    if not scenario.stsa.enabled:
        raise ScenarioError("stsa.enabled: false leaves nothing to replay")
    if "stsa" in scenario.area_blocks or "aip" in scenario.area_blocks:
        raise ScenarioError("area_blocks: a replay builds the shipped STSa "
                            "and AIP, not the blocks the scenario names")
    learned, names, _ = load_learned(model_path)
    check_fits(scenario, learned)
    if learned.stsa is None or learned.aip is None:
        raise ModelFileError(f"model file '{model_path}' has no STSa and "
                             "AIP to replay")
    seen_through = feature_views(scenario)
    views = [v for v in scenario.view_names() if v != "v0"]
    tolerant = {v for v in views if learned.stsp[seen_through[v]]
                .tolerant_model is not None}
    streams = stsa_streams(scenario, views, tolerant)
    n = scenario.stsp.n_components
    period = 1.0 / scenario.camera.fps
    stsa = STSa(config=scenario.stsa, streams=streams, n_features=n,
                period=period, learning=False,
                memory=recall_memory(learned.stsa, scenario.stsa),
                responses=learned.stsa_units)
    features, segments = {}, {}
    for s in streams:
        view = s.name.removesuffix("_tolerant")
        port = "tolerant_slow_features" if s.fallback_only \
            else "slow_features"
        t, x = _logged(signals, f"stsp_{view}.{port}", run_dir)
        # The sample at time t is what the memory read at that frame (both
        # see STSp's output before its update at t).
        features[s.name] = (np.round(t * fps).astype(int), x)
        if not s.fallback_only:
            t, x = _logged(signals, f"stsp_{view}.last_segment", run_dir)
            new = np.flatnonzero(np.diff(np.r_[0, x[:, 0]]) > 0)
            segments[s.name] = [(int(x[i, 1]), int(x[i, 2]),
                                 int(round(t[i] * fps))) for i in new]
    recalls = stsa.recall_logged(features, segments)
    aip = AIP(streams=views, period=period, learning=False,
              memory=learned.aip)
    aip_context = aip.CreateDefaultContext()

    def answer(record):
        return aip.motor_class(aip_context, record.response, record.score)

    _, _, truth = truth_of(_logged(signals, "partner.q_sensed", run_dir),
                           phase_schedule(ran, "recall"), ran, "partner")
    if [(g.start, g.end) for g in truth] != [tuple(t) for t in
                                             logged_truth.tolist()]:
        raise ScenarioError(f"'{report_path}': its scenario's recall "
                            "schedule is not the one its signals logged")
    trained = set(scenario.view_names(trained_only=True))
    run_rows = report["recall"]["per_view"]
    per_view, records = {}, {}
    for v in views:
        per_view[v], _, _ = recall_table(recalls[v], truth, answer, names,
                                          trained=v in trained)
        per_view[v]["seen_through"] = seen_through[v]
        records[v] = [{"first": r.first, "last": r.last,
                       "visual_class": None if r.label is FAILED
                       else r.label, "motor_class": names.get(answer(r)),
                       "confidence": r.score} for r in recalls[v]]
    return {"per_view": per_view, "recalls": records,
            "run": {v: run_rows.get(v) for v in views}}


def replay_table(result: dict) -> str:
    """The replay's recall beside the run's, per view, as Markdown."""
    lines = ["| view | trained | right / wrong / failed (run) | right / "
             "wrong / failed (replay) | never babbled rejected (run) | "
             "(replay) |", "|---|---|---|---|---|---|"]
    for v, row in result["per_view"].items():
        run = result["run"].get(v) or {}

        def cells(r):
            return " / ".join(str(r.get(k, "-")) for k in
                              ("correct", "wrong", "failed"))

        def unknown(r):
            return (f"{r['unknown_rejected']} of {r['unknown_trials']}"
                    if r.get("unknown_trials") else "-")
        lines.append(f"| {v} | {'yes' if row['trained'] else 'no'} | "
                     f"{cells(run)} | {cells(row)} | {unknown(run)} | "
                     f"{unknown(row)} |")
    return "\n".join(lines) + "\n"
