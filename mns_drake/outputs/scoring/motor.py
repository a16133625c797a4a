"""F5's motor classes (Figs 13-14) and what the association phase
memorized (PF, STSa)."""

from __future__ import annotations

import dataclasses

import numpy as np

from mns_drake.areas.f5 import F5State, make_repertoire
from mns_drake.diagram.phase_types import MnsDiagram
from mns_drake.outputs.scoring.metrics import aligned_rms
from mns_drake.outputs.scoring.truth import mean_or_none, true_label


def f5_segments(state: F5State, q_sensed, joints) -> list:
    """The angles of the ``joints`` F5 learns (frames x joints: those the
    repertoire moves) of every segment it learned while babbling (its
    ``state``), in order."""
    moved = q_sensed[:, joints]
    return [moved[first:last + 1] for first, last, _ in state.learned]


def vigilance_point(config, rho: float, segments) -> dict:
    """One point of the compression/error sweep (Figs 13-14): a new
    repertoire of ``config`` at vigilance ``rho``, learned from
    ``segments`` (``f5_segments``). The points are independent: a run
    computes them beside its later phases (``shards.Beside``)."""
    model = make_repertoire(dataclasses.replace(config, vigilance=rho))
    for segment in segments:
        model.learn_segment(segment)
    return {"vigilance": rho, "nodes": model.n_nodes_,
            "motor_classes": len(model.classes_),
            "compression_ratio": model.compression_ratio(),
            "generalization_error": model.generalization_error()}


def score_f5(state: F5State, truth, q_sensed, scenario, sweep=None) -> dict:
    """F5's motor classes (its ``state`` after babbling) against the true
    actions, regeneration error, and the compression/error sweep over
    vigilance (Figs 13-14): ``sweep``, its points (``vigilance_point`` at
    each of ``scenario.f5.sweep_vigilance``) if already computed."""
    repertoire = state.repertoire
    segments = [(first, last, c, true_label(first, last, truth))
                for first, last, c in state.learned]
    names = {}
    for c in range(len(repertoire.classes_)):
        labels = [lab for _, _, k, lab in segments if k == c and lab]
        names[c] = max(set(labels), key=labels.count) if labels else None
    labelled = [(c, lab) for _, _, c, lab in segments if lab]
    purity = (sum(names[c] == lab for c, lab in labelled) / len(labelled)
              if labelled else 0.0)
    moved = f5_segments(state, q_sensed,
                        scenario.repertoire.model().moved_joints())
    rms = [aligned_rms(repertoire.classes_[c].generate(len(O)), O)
           for O, (_, _, c, _) in zip(moved, segments)]
    if sweep is None:
        sweep = [vigilance_point(scenario.f5, rho, moved)
                 for rho in scenario.f5.sweep_vigilance]
    true_actions = {g.label for g in truth}
    return {
        "nodes": repertoire.n_nodes_,
        "motor_classes": len(repertoire.classes_),
        "true_actions": len(true_actions),
        "segments_learned": len(segments),
        "class_purity": purity,
        "class_names": {str(c): n for c, n in names.items()},
        "compression_ratio": repertoire.compression_ratio(),
        "generalization_error": repertoire.generalization_error(),
        "regeneration_rms_rad": {
            "mean": mean_or_none(rms),
            "median": float(np.median(rms)) if rms else None,
            "max": float(max(rms)) if rms else None,
            "share_below_0_05": mean_or_none([r < 0.05 for r in rms])},
        "vigilance_sweep": sweep,
    }


def score_association(mns: MnsDiagram, context) -> dict:
    """What PF and STSa memorized in the association phase."""
    def summary(area):
        state = area.state(area.GetMyContextFromRoot(context))
        per_stream = {}
        for stream, *_ in state.learned:
            per_stream[stream] = per_stream.get(stream, 0) + 1
        return {"pairs_learned": len(state.learned),
                "per_stream": per_stream, "unpaired": state.unpaired,
                "episodes_joined": state.joined,
                "visual_classes": len(state.memory.memory_)}

    result = {"primitives": len(mns.schedule.primitives),
              "pf": summary(mns.pf)}
    if mns.stsa is not None:
        result["stsa"] = summary(mns.stsa)
        result["stsa"]["units"] = len(
            mns.stsa.state(mns.stsa.GetMyContextFromRoot(context)).responses)
    return result
