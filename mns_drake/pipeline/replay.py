"""The recall of a run decided again on its logged streams: ``mns-drake
replay RUN_DIR [SCENARIO.yaml ...]``.

The recall phase logs what PF and STSa read from every view
(``signals.npz``: each view's slow features, its view-tolerant ones and
the segments its STSp found, the self view's noisy copies too) and the run
saves what was learned (``model.npz``). So PF's and STSa's decisions, and
AIP's answer to each of STSa's, can be made again from them without
simulating anything: the areas are built from the model, fed the logged
streams (``VisualMemory.recall_logged``) and scored as the report scores
them (``scoring.recall``). With the run's own scenario the replay is the
report's recall, view by view and primitive by primitive, and its noise
curve's recall rates (``tests/test_run.py``); with other recall tests
(the ``pf`` and ``stsa`` fields, laid over the run's scenario) it is what
they would have recalled from the same frames, in seconds where
``mns-drake recall`` simulates for minutes. docs/view_invariance.md
("Replaying the recall") has what it was used for.

Only PF's and STSa's recall settings may differ from the run's scenario:
anything else (the cameras, the schedule, STSp) changes the frames
themselves, which only a new recall simulates. Imitation is F5 playing
what PF recalled in the simulation, so it is not replayed.
"""

from __future__ import annotations

import json
import pathlib

import numpy as np
from pydrake.common.yaml import yaml_dump_typed

from mns_drake.areas.aip import AIP
from mns_drake.areas.pf import PF
from mns_drake.areas.stsa import STSa
from mns_drake.areas.visual_memory import recall_memory
from mns_drake.learning.tgar_am import FAILED
from mns_drake.outputs.scoring.recall import noise_rows, recall_table
from mns_drake.outputs.scoring.truth import truth_of
from mns_drake.outputs.signals import load_signals
from mns_drake.perception.seen_through import (
    pf_streams,
    stsa_streams,
)
from mns_drake.persistence import ModelFileError, model_digest
from mns_drake.pipeline.saved_model import check_fits, load_learned
from mns_drake.pipeline.simulation import phase_schedule
from mns_drake.scenario import ScenarioError, load_scenario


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


# A view's row fields that say how the run routed it.
ROUTE_FIELDS = ("seen_through", "routed_by", "vote_shares",
                "nearest_by_geometry")

# The blocks whose recall settings a replay may change.
REPLAYED = ("pf", "stsa")


def _only_recall_differs(ran, scenario) -> None:
    a, b = _top_level(ran), _top_level(scenario)
    for field in sorted(a.keys() | b.keys()):
        if field not in REPLAYED and a.get(field) != b.get(field):
            raise ScenarioError(
                f"{field}: differs from the run's scenario; a replay "
                "decides the run's recall again from its logged frames, "
                "so only pf's and stsa's fields may change (run "
                "'mns-drake recall' for anything else)")


def _logged(signals, name, run_dir):
    try:
        return signals[name]
    except KeyError:
        raise ScenarioError(
            f"'{run_dir / 'signals.npz'}' lacks recall/{name}: the run's "
            "log_signals must keep STSp's slow_features, "
            "tolerant_slow_features and last_segment") from None


def _logged_streams(signals, run_dir, streams, fps, *, port_of,
                    features_of, segments_of) -> tuple:
    """(features, segments) of ``streams`` as ``recall_logged`` takes
    them, from the run's log: the STSp stream ``features_of(s)``'s
    ``port_of(s)`` and ``segments_of(s)``'s segments (None: a stream that
    only answers as another's fallback)."""
    features, segments = {}, {}
    for s in streams:
        t, x = _logged(signals, f"stsp_{features_of(s)}.{port_of(s)}",
                       run_dir)
        # The sample at time t is what the memory read at that frame (both
        # see STSp's output before its update at t).
        features[s.name] = (np.round(t * fps).astype(int), x)
        if segments_of(s) is not None:
            t, x = _logged(signals, f"stsp_{segments_of(s)}.last_segment",
                           run_dir)
            new = np.flatnonzero(np.diff(np.r_[0, x[:, 0]]) > 0)
            segments[s.name] = [(int(x[i, 1]), int(x[i, 2]),
                                 int(round(t[i] * fps))) for i in new]
    return features, segments


def _records(recalls, answer, names) -> list:
    return [{"first": r.first, "last": r.last,
             "visual_class": None if r.label is FAILED else r.label,
             "motor_class": names.get(answer(r)), "confidence": r.score}
            for r in recalls]


def replay_recall(run_dir, scenarios=(), *, overrides: str | None = None,
                  model_path=None, extra=()) -> dict:
    """PF's recall of the self view and its noisy copies, and STSa's and
    AIP's of every other perspective, of the run in ``run_dir`` decided
    again on its logged streams, under the run's scenario with
    ``scenarios``, ``overrides`` and ``extra`` ((what it is, YAML text),
    ...) laid over it (PF's and STSa's fields only). Returns
    {"per_view": view -> the report's per-view recall row
    (``scoring.recall``; v0 is PF's), "noise": each noisy copy's recall
    rate cut by its own STSp and by the clean view's segments (the
    report's ``noise`` rows without the segmentation, which a replay does
    not redo), "recalls": view -> each recall's frames, visual class,
    motor class (names; None: failed) and confidence, "run": view -> the
    run's own row}."""
    run_dir = pathlib.Path(run_dir)
    report_path, report, model_path, signals, logged_truth, fps = \
        _run_files(run_dir, model_path)
    base = (f"'{report_path}' (its scenario)", report["scenario"])
    ran = load_scenario(base=base)
    scenario = load_scenario(scenarios, overrides=overrides, base=base,
                             extra=extra)
    _only_recall_differs(ran, scenario)
    replaced = [a for a in ("pf", "stsa", "aip")
                if a in scenario.area_blocks]
    if replaced:
        raise ScenarioError(f"area_blocks: a replay builds the shipped "
                            f"PF, STSa and AIP, not the {replaced[0]} "
                            "block the scenario names")
    learned, names, _ = load_learned(model_path)
    check_fits(scenario, learned)
    if scenario.stsa.enabled and (learned.stsa is None or learned.aip is
                                  None):
        raise ModelFileError(f"model file '{model_path}' has no STSa and "
                             "AIP to replay")
    _, _, truth = truth_of(_logged(signals, "partner.q_sensed", run_dir),
                           phase_schedule(ran, "recall"), ran, "partner")
    if [(g.start, g.end) for g in truth] != [tuple(t) for t in
                                             logged_truth.tolist()]:
        raise ScenarioError(f"'{report_path}': its scenario's recall "
                            "schedule is not the one its signals logged")
    n = scenario.stsp.n_components
    period = 1.0 / scenario.camera.fps
    run_rows = report["recall"]["per_view"]
    per_view, records = {}, {}

    noisy = list(scenario.noise_streams())
    streams = pf_streams(scenario, noisy)
    pf = PF(scenario.pf, streams=streams, n_features=n, period=period,
            learning=False, memory=recall_memory(learned.pf, scenario.pf))
    pf_recalls = pf.recall_logged(*_logged_streams(
        signals, run_dir, streams, fps, port_of=lambda s: "slow_features",
        features_of=lambda s: s.features_from,
        segments_of=lambda s: s.segments_from))

    def pf_row(stream):
        return recall_table(pf_recalls[stream], truth, lambda r: r.response,
                            names, trained=True)[0]
    per_view["v0"] = pf_row("v0")
    records["v0"] = _records(pf_recalls["v0"], lambda r: r.response, names)
    noise = noise_rows(
        scenario, lambda stream: pf_row(stream)["recall_rate_pct"])

    if scenario.stsa.enabled:
        stsa_rows, stsa_records = _replay_stsa(
            scenario, learned, signals, run_dir, fps, run_rows, truth, names)
        per_view.update(stsa_rows)
        records.update(stsa_records)
    for v, row in per_view.items():
        # The route is the run's (the features were read through it).
        row.update({key: value for key, value in (run_rows.get(v) or {})
                    .items() if key in ROUTE_FIELDS})
    return {"per_view": per_view, "noise": noise, "recalls": records,
            "run": {v: run_rows.get(v) for v in per_view}}


def _replay_stsa(scenario, learned, signals, run_dir, fps, run_rows, truth,
                 names) -> tuple:
    """(view -> recall row, view -> records) of STSa and AIP on every
    perspective's logged streams, each read through the run's route."""
    n = scenario.stsp.n_components
    period = 1.0 / scenario.camera.fps
    per_view, records = {}, {}
    # Each view as the run routed it: its features were read so.
    views = [v for v in scenario.view_names() if v != "v0"]
    seen_through = {v: (run_rows.get(v) or {}).get("seen_through", v)
                    for v in views}
    tolerant = {v for v in views if learned.stsp[seen_through[v]]
                .tolerant_model is not None}
    streams = stsa_streams(scenario, views, tolerant, seen_through)
    stsa = STSa(config=scenario.stsa, streams=streams, n_features=n,
                period=period, learning=False,
                memory=recall_memory(learned.stsa, scenario.stsa),
                responses=learned.stsa_units)
    recalls = stsa.recall_logged(*_logged_streams(
        signals, run_dir, streams, fps,
        port_of=lambda s: "tolerant_slow_features" if s.fallback_only
        else "slow_features",
        features_of=lambda s: s.features_from,
        segments_of=lambda s: None if s.fallback_only else s.segments_from))
    aip = AIP(streams=views, period=period, learning=False,
              memory=learned.aip)
    aip_context = aip.CreateDefaultContext()

    def answer(record):
        return aip.motor_class(aip_context, record.response,
                               record.score)

    trained = set(scenario.view_names(trained_only=True))
    for v in views:
        per_view[v], _, _ = recall_table(recalls[v], truth, answer,
                                          names, trained=v in trained)
        records[v] = _records(recalls[v], answer, names)
    return per_view, records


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
