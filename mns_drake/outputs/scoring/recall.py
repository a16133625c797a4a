"""Table 2: recall per view; the noise curve (Fig 15), early recognition
and imitation, from a recall phase's diagram and context.

A true primitive is answered by the recall whose frames overlap it most;
it is right when that recall's motor class is named by its true action.
"""

from __future__ import annotations

import dataclasses
from collections import Counter

import numpy as np

from mns_drake.diagram.phase_types import MnsDiagram
from mns_drake.intervals import frames, most_overlapping
from mns_drake.outputs.scoring.metrics import aligned_rms, segmentation_scores
from mns_drake.outputs.scoring.truth import mean_or_none, true_primitives
from mns_drake.perception.seen_through import clean_cut, feature_views


def recall_table(records, truth, class_of, names, *, trained: bool):
    """One stream's recall: per true primitive, the overlapping recall's
    motor class named by its true action (failed: none or FAILED).

    A primitive no motor class is named by was never babbled (the open
    set): it is counted apart, rejected when its recall failed
    explicitly, and stays out of the recall rate."""
    correct = failed = unknown = rejected = 0
    known = set(names.values())
    confusion = {}      # true label -> Counter of recalled labels
    outcomes = []
    for g in truth:
        r = most_overlapping(frames(g.start, g.end), records,
                             lambda r: frames(r.first, r.last))
        c = class_of(r) if r is not None else -1
        recalled = names.get(c) if c >= 0 else None
        if g.label in known:
            failed += recalled is None
            correct += recalled == g.label
        else:
            unknown += 1
            rejected += recalled is None
        confusion.setdefault(g.label, Counter())[recalled or "FAILED"] += 1
        outcomes.append((g, r, recalled))
    trials = len(truth) - unknown
    return {"trained": trained, "trials": trials, "correct": correct,
            "recall_rate_pct": 100.0 * correct / max(trials, 1),
            "failed": failed, "wrong": trials - correct - failed,
            "unknown_trials": unknown, "unknown_rejected": rejected,
            "unknown_rejected_pct": 100.0 * rejected / unknown
            if unknown else None,
            "recalls": len(records),
            "joined_recalls": sum(r.episodes > 1 for r in records),
            "confusion": {label: dict(row) for label, row in
                          confusion.items()}}, confusion, outcomes


def route_rows(per_view: dict, routes: dict, scenario) -> None:
    """Adds to each view's row the channel it was read through
    (``seen_through``), how that was chosen (``routed_by``: pixels or
    declared), each candidate channel's vote share, and the channel
    nearest by declared pose (``nearest_by_geometry``: a diagnostic,
    computed here, outside the model's path)."""
    nearest = feature_views(scenario)
    for v, row in per_view.items():
        route = routes.get(v)
        row["seen_through"] = v if route is None else route.channel
        row["routed_by"] = "own" if route is None else route.by
        row["vote_shares"] = {} if route is None else dict(route.vote_shares)
        row["nearest_by_geometry"] = nearest.get(v, v)


def recall_summary(per_view: dict) -> dict:
    """Table 2's totals of per-view rows (``recall_table``): the trained
    views' recall rate, the views never trained's right and wrong shares,
    and the open set's share rejected (None where no row has any)."""
    def share(rows, key="correct"):
        return 100.0 * sum(v[key] for v in rows) / max(
            sum(v["trials"] for v in rows), 1)

    trained_rows = [v for v in per_view.values() if v["trained"]]
    untrained_rows = [v for v in per_view.values() if not v["trained"]]
    unknown = [v for v in per_view.values() if v.get("unknown_trials")]
    return {
        "overall_pct": share(trained_rows),
        "never_trained": {
            "recall_pct": share(untrained_rows),
            "wrong_pct": share(untrained_rows, "wrong"),
            "views": len(untrained_rows)} if untrained_rows else None,
        "open_set": {
            "rejected_pct": 100.0 * sum(v["unknown_rejected"]
                                        for v in unknown)
            / sum(v["unknown_trials"] for v in unknown),
            "per_view_rejected_pct": {
                view: v["unknown_rejected_pct"]
                for view, v in per_view.items()
                if v.get("unknown_trials")}} if unknown else None}


# A per-view row's counts, which pool by summing.
_COUNTS = ("trials", "correct", "failed", "wrong", "unknown_trials",
           "unknown_rejected", "recalls", "joined_recalls")


def pooled_rows(runs) -> dict:
    """View -> one per-view row (``recall_table``'s fields) of the rows of
    ``runs`` (each view -> row, e.g. several seeds' reports): the counts
    summed, the rates of the sums, the confusions added."""
    pooled = {}
    for per_view in runs:
        for view, row in per_view.items():
            into = pooled.setdefault(view, {
                "trained": row["trained"], **dict.fromkeys(_COUNTS, 0),
                "confusion": {}, "seen_through": row.get("seen_through")})
            if into["trained"] != row["trained"]:
                raise ValueError(f"view '{view}' is trained in one run and "
                                 "not in another: their rows do not pool")
            for key in _COUNTS:
                into[key] += row[key]
            for label, recalled in row["confusion"].items():
                total = into["confusion"].setdefault(label, {})
                for name, n in recalled.items():
                    total[name] = total.get(name, 0) + n
    for row in pooled.values():
        row["recall_rate_pct"] = 100.0 * row["correct"] / max(
            row["trials"], 1)
        row["unknown_rejected_pct"] = (
            100.0 * row["unknown_rejected"] / row["unknown_trials"]
            if row["unknown_trials"] else None)
    return pooled


def noise_rows(scenario, rate) -> list:
    """Fig 15's rows of the self view's noisy copies (the clean view's
    row aside), raw before denoised, each by density: ``rate(stream)`` is
    a PF stream's recall rate, the copy's cut by its own STSp and by the
    clean self view's segments (``clean_cut``)."""
    rows = [{"salt_pepper": density, "denoise": bool(median),
             "stream": name, "recall_rate_pct": rate(name),
             "clean_segments_recall_pct": rate(clean_cut(name))}
            for name, (density, median) in scenario.noise_streams().items()]
    return sorted(rows, key=lambda row: (row["denoise"],
                                         row["salt_pepper"]))


def _merge_confusion(total: dict, confusion: dict) -> None:
    for label, row in confusion.items():
        total.setdefault(label, Counter()).update(row)


def early_recognition(memory, labels, V, true_label, class_of_label, names,
                      fractions) -> float:
    """The share of a primitive seen before its recalled class is right and
    stays right: prefixes of V (``recall_auto(partial=True)``) at each
    fraction, then the whole; 1.0 if the whole is not recalled right."""
    earliest = 1.0
    for f in sorted(fractions, reverse=True):
        n = max(2, int(np.ceil(f * len(V))))
        label, _ = memory.recall_auto(V[:n], labels=labels,
                                      partial=n < len(V))
        if label is None or names.get(class_of_label(label)) != true_label:
            break
        earliest = f
    return earliest


@dataclasses.dataclass
class RecallData:
    """What a recall phase's scoring reads, taken from its diagram and
    context (``recall_data``): plain values, so that the recall phases of
    shards of the cameras (``mns_drake/sharding.py``) merge into one."""
    # The cameras, in the diagram's order.
    views: list
    truth: list
    q_partner: np.ndarray
    q_observer: np.ndarray
    # Stream -> PF's recall records; view -> STSa's, and AIP's answer to
    # each (None without STSa).
    pf_recalls: dict
    stsa_recalls: dict | None
    aip_classes: dict | None
    # Stream -> the primitives its STSp found (the self view and its noisy
    # copies).
    segments: dict
    pf_memory: object
    pf_labels_v0: list
    # F5: each primitive played (recalls seen, first frame, frames, class).
    played: list
    # View -> routing.Route of each perspective.
    routes: dict = dataclasses.field(default_factory=dict)
    # A recall of behaviours: stream -> the behaviour level's ``Named``
    # chains (None: a recall of primitives), and F5: each behaviour played
    # (behaviours seen, first frame, frames, classes).
    behaviour_chains: dict | None = None
    played_sequences: list = dataclasses.field(default_factory=list)


def recall_data(mns: MnsDiagram, context, scenario) -> RecallData:
    """The recall phase's ``RecallData``."""
    def mine(system):
        return system.GetMyContextFromRoot(context)

    _, q_partner, truth = true_primitives(mns, context, scenario, "partner")
    _, q_observer = mns.log(context, "observer.q_sensed")
    pf_state = mns.pf.state(mine(mns.pf))
    stsa_recalls = aip_classes = None
    if mns.stsa is not None:
        stsa_recalls = dict(mns.stsa.state(mine(mns.stsa)).recalls)
        aip_context = mine(mns.aip)
        aip_classes = {view: [mns.aip.motor_class(aip_context, r.response,
                                                  r.score) for r in records]
                       for view, records in stsa_recalls.items()}
    segments = {stream: list(area.channel(mine(area)).segmenter_.segments_)
                for stream, area in mns.stsp.items()
                if stream == "v0" or stream in scenario.noise_streams()}
    f5_state = mns.f5.state(mine(mns.f5))
    return RecallData(
        views=list(mns.scene.cameras), truth=truth, q_partner=q_partner,
        q_observer=q_observer, pf_recalls=dict(pf_state.recalls),
        stsa_recalls=stsa_recalls, aip_classes=aip_classes,
        segments=segments, pf_memory=pf_state.memory,
        pf_labels_v0=mns.pf.labels_of(pf_state.memory, "v0"),
        played=list(f5_state.played),
        played_sequences=list(f5_state.played_sequences),
        routes=dict(mns.routes),
        behaviour_chains=None if mns.behaviours is None
        else mns.behaviours.named(mine(mns.behaviours)))


def score_recall(data: RecallData, scenario, learned, names) -> dict:
    """Table 2, the noise curve (Fig 15), early recognition and imitation
    from a recall phase's ``RecallData``."""
    truth = data.truth
    pf_recalls = data.pf_recalls
    pf_class = lambda r: r.response  # noqa: E731
    trained = set(scenario.view_names(trained_only=True)) & set(learned.stsp)
    per_view, aip_per_view, confusion = {}, {}, {}
    outcomes_v0 = []
    views = data.views
    if data.stsa_recalls is not None:
        for view in views:
            records = data.stsa_recalls[view]
            answers = {id(r): c for r, c in zip(records,
                                                data.aip_classes[view])}
            aip_per_view[view], conf, _ = recall_table(
                records, truth, lambda r, answers=answers: answers[id(r)],
                names, trained=view in trained)
            if view != "v0":
                per_view[view] = aip_per_view[view]
                if view in trained:
                    _merge_confusion(confusion, conf)
    per_view["v0"], conf, outcomes_v0 = recall_table(
        pf_recalls["v0"], truth, pf_class, names, trained=True)
    _merge_confusion(confusion, conf)
    # Without STSa (an ablation) only the self view is recalled: the other
    # views have no row and stay out of every mean.
    not_recalled = [v for v in views if v not in per_view]
    per_view = {v: per_view[v] for v in views if v in per_view}
    route_rows(per_view, data.routes, scenario)

    summary = recall_summary(per_view)

    noise = _noise(data, scenario, per_view["v0"], names)
    early = _early_recognition(data, outcomes_v0, names)
    imitation = _imitation(data, outcomes_v0, names,
                           scenario.repertoire.model().moved_joints())
    return {
        "recall": {"per_view": per_view,
                   "overall_pct": summary["overall_pct"],
                   "not_recalled": not_recalled,
                   "never_trained": summary["never_trained"],
                   "open_set": summary["open_set"],
                   "confusion": confusion,
                   "pathways": {"pf": {"v0": per_view["v0"]},
                                "aip": aip_per_view}},
        "imitation": imitation_summary(imitation),
        "noise": noise,
        "early_recognition_fraction": mean_or_none(early),
        "early_recognition": {"fractions": early},
        "true_primitives": len(truth),
    }


def imitation_summary(primitives: list) -> dict:
    """The imitation's mean and largest joint RMS over the primitives
    played (``rms_rad`` each); None when nothing was played."""
    rms = [m["rms_rad"] for m in primitives]
    return {"joint_rmse_rad": mean_or_none(rms),
            "max_rmse_rad": max(rms, default=None), "primitives": primitives}


def _noise(data: RecallData, scenario, v0_row: dict, names) -> list:
    """Fig 15: the self view and its noisy copies, each cut by its own
    STSp (the headline) and by the clean self view's segments (a
    diagnostic), with each stream's segmentation."""
    true_frames = [(g.start, g.end) for g in data.truth]

    def segmentation(stream):
        found = data.segments[stream]
        s = segmentation_scores(true_frames, found)
        return {"boundary_f1": s["boundary_f1"], "precision": s["precision"],
                "recall": s["recall"], "segments": len(found)}

    def rate(stream):
        return recall_table(data.pf_recalls[stream], data.truth,
                            lambda r: r.response, names,
                            trained=True)[0]["recall_rate_pct"]

    return [{"salt_pepper": 0.0, "denoise": False, "stream": "v0",
             "recall_rate_pct": v0_row["recall_rate_pct"],
             "clean_segments_recall_pct": v0_row["recall_rate_pct"],
             "segmentation": segmentation("v0")}] + [
        dict(row, segmentation=segmentation(row["stream"]))
        for row in noise_rows(scenario, rate)]


def _early_recognition(data: RecallData, outcomes_v0, names) -> list:
    """The share of each primitive the self view (PF) recalled right
    that was seen before its class was right for good."""
    labels = data.pf_labels_v0
    class_of_label = data.pf_memory.recall_hetero
    fractions = np.linspace(0.1, 1.0, 10)
    return [early_recognition(data.pf_memory, labels, r.V, g.label,
                              class_of_label, names, fractions)
            for g, r, recalled in outcomes_v0 if recalled == g.label]


def _imitation(data: RecallData, outcomes_v0, names, joints) -> list:
    """Each primitive the observer played after a self-view recall against
    the partner's demonstration (the ``joints`` the repertoire moves,
    DTW)."""
    q_observer = data.q_observer
    by_record = {id(r): g for g, r, _ in outcomes_v0 if r is not None}
    records = data.pf_recalls["v0"]
    imitation = []
    played = data.played
    for k, (count, start, n_frames, c) in enumerate(played):
        g = by_record.get(id(records[count - 1]))
        if g is None:
            continue
        stop = min(start + n_frames, len(q_observer),
                   played[k + 1][1] if k + 1 < len(played) else np.inf)
        executed = q_observer[start:int(stop), joints]
        demo = data.q_partner[g.start:g.end + 1, joints]
        if len(executed) >= 2:
            imitation.append({"label": g.label,
                              "played": names.get(c),
                              "rms_rad": aligned_rms(executed, demo)})
    return imitation
