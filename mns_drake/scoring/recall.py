"""Table 2: recall per view; the noise curve (Fig 15), early recognition
and imitation, from a recall phase's diagram and context.

A true primitive is answered by the recall whose frames overlap it most;
it is right when that recall's motor class is named by its true action.
"""

from __future__ import annotations

from collections import Counter

import numpy as np

from mns_drake.build import MnsDiagram, feature_views
from mns_drake.intervals import frames, most_overlapping
from mns_drake.robot.darwin_op import ARM_INDICES
from mns_drake.scoring.metrics import aligned_rms
from mns_drake.scoring.truth import mean, true_primitives


def _recall_table(records, truth, class_of, names, *, trained: bool):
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


def score_recall(mns: MnsDiagram, context, scenario, learned, names,
                 ) -> dict:
    """Table 2, the noise curve (Fig 15), early recognition and imitation
    from a recall phase's diagram and context."""
    def mine(system):
        return system.GetMyContextFromRoot(context)

    times, q_partner, truth = true_primitives(mns, context, scenario,
                                               "partner")
    pf_state = mns.pf.state(mine(mns.pf))
    pf_class = lambda r: r.response  # noqa: E731
    trained = set(scenario.view_names(trained_only=True)) & set(learned.stsp)
    per_view, aip_per_view, confusion = {}, {}, {}
    outcomes_v0 = []
    views = list(mns.scene.cameras)
    if mns.stsa is not None:
        stsa_state = mns.stsa.state(mine(mns.stsa))
        aip_context = mine(mns.aip)

        def aip_class(r):
            return mns.aip.motor_class(aip_context, r.response, r.score)

        for view in views:
            aip_per_view[view], conf, _ = _recall_table(
                stsa_state.recalls[view], truth, aip_class, names,
                trained=view in trained)
            if view != "v0":
                per_view[view] = aip_per_view[view]
                if view in trained:
                    _merge_confusion(confusion, conf)
    per_view["v0"], conf, outcomes_v0 = _recall_table(
        pf_state.recalls["v0"], truth, pf_class, names, trained=True)
    _merge_confusion(confusion, conf)
    # Without STSa (an ablation) only the self view is recalled: the other
    # views have no row and stay out of every mean.
    not_recalled = [v for v in views if v not in per_view]
    per_view = {v: per_view[v] for v in views if v in per_view}
    seen_through = feature_views(scenario)
    for v, row in per_view.items():
        row["seen_through"] = seen_through.get(v, v)

    def share(rows, key="correct"):
        return 100.0 * sum(v[key] for v in rows) / max(
            sum(v["trials"] for v in rows), 1)

    trained_rows = [v for v in per_view.values() if v["trained"]]
    untrained_rows = [v for v in per_view.values() if not v["trained"]]
    overall = share(trained_rows)
    never_trained = {
        "recall_pct": share(untrained_rows),
        "wrong_pct": share(untrained_rows, "wrong"),
        "views": len(untrained_rows)} if untrained_rows else None
    unknown = [v for v in per_view.values() if v.get("unknown_trials")]
    open_set = {
        "rejected_pct": 100.0 * sum(v["unknown_rejected"] for v in unknown)
        / sum(v["unknown_trials"] for v in unknown),
        "per_view_rejected_pct": {
            view: v["unknown_rejected_pct"] for view, v in per_view.items()
            if v.get("unknown_trials")}} if unknown else None

    # Fig 15: the self view's noisy copies, delimited by its clean segments.
    noise = [{"salt_pepper": 0.0, "denoise": False,
              "recall_rate_pct": per_view["v0"]["recall_rate_pct"]}]
    for name, (density, median) in scenario.noise_streams().items():
        table, _, _ = _recall_table(pf_state.recalls[name], truth, pf_class,
                                    names, trained=True)
        noise.append({"salt_pepper": density, "denoise": bool(median),
                      "recall_rate_pct": table["recall_rate_pct"],
                      "stream": name})
    noise.sort(key=lambda row: (row["denoise"], row["salt_pepper"]))

    # Early recognition on the self view (PF).
    labels = mns.pf.labels_of(pf_state.memory, "v0")
    class_of_label = pf_state.memory.recall_hetero
    fractions = np.linspace(0.1, 1.0, 10)
    early = [early_recognition(pf_state.memory, labels, r.V, g.label,
                               class_of_label, names, fractions)
             for g, r, recalled in outcomes_v0 if recalled == g.label]

    # Imitation: each primitive the observer played after a self-view
    # recall against the partner's demonstration (arm joints, DTW).
    _, q_observer = mns.log(context, "observer.q_sensed")
    f5_state = mns.f5.state(mine(mns.f5))
    by_record = {id(r): g for g, r, _ in outcomes_v0 if r is not None}
    records = pf_state.recalls["v0"]
    imitation = []
    played = f5_state.played
    for k, (count, start, n_frames, c) in enumerate(played):
        g = by_record.get(id(records[count - 1]))
        if g is None:
            continue
        stop = min(start + n_frames, len(q_observer),
                   played[k + 1][1] if k + 1 < len(played) else np.inf)
        executed = q_observer[start:int(stop), ARM_INDICES]
        demo = q_partner[g.start:g.end + 1, ARM_INDICES]
        if len(executed) >= 2:
            imitation.append({"label": g.label,
                              "played": names.get(c),
                              "rms_rad": aligned_rms(executed, demo)})
    return {
        "recall": {"per_view": per_view, "overall_pct": overall,
                   "not_recalled": not_recalled,
                   "never_trained": never_trained, "open_set": open_set,
                   "confusion": confusion,
                   "pathways": {"pf": {"v0": per_view["v0"]},
                                "aip": aip_per_view}},
        "imitation": {
            "joint_rmse_rad": mean([m["rms_rad"] for m in imitation]),
            "max_rmse_rad": max([m["rms_rad"] for m in imitation],
                                default=0.0),
            "primitives": imitation},
        "noise": noise,
        "early_recognition_fraction": mean(early),
        "early_recognition": {"fractions": early},
        "true_primitives": len(truth),
    }
