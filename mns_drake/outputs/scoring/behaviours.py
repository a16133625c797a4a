"""Behaviours recognised and imitated, from a recall of behaviours.

The observer's behaviour map (learning/behaviour_map.py) learns each
behaviour from its trained views' recalls of its watched performances
(the schedule's ``watched`` chains, named by the teacher: the sequence of
motor classes most views agree on), then names the chains every view
recalls. A performed chain is answered by the chain the
view found that overlaps it most: a behaviour is right when named by its
name; a chain that is no behaviour is rejected when named none.
"""

from __future__ import annotations

from collections import Counter

from mns_drake.intervals import frames, most_overlapping
from mns_drake.learning.behaviour_map import BehaviourMap, Chain, Recalled
from mns_drake.outputs.scoring.metrics import aligned_rms
from mns_drake.outputs.scoring.truth import mean_or_none


def stream_recalls(data) -> dict:
    """View -> its ``Recalled`` primitives in frame order: the self view's
    from PF, every other view's from STSa and AIP (``RecallData``)."""
    streams = {"v0": [Recalled(r.first, r.last, int(r.response))
                      for r in data.pf_recalls["v0"]]}
    for view, records in (data.stsa_recalls or {}).items():
        # STSa's other streams (a channel's view-tolerant features) are
        # no camera's.
        if view != "v0" and view in data.views:
            streams[view] = [Recalled(r.first, r.last, int(c)) for r, c in
                             zip(records, data.aip_classes[view])]
    return {view: sorted(rs, key=lambda r: r.first)
            for view, rs in streams.items()}


def performed_chains(schedule, fps: float) -> list:
    """(``ScheduledChain``, (first, last) frames) of each chain the
    partner performed."""
    return [(c, tuple(int(round(t * fps)) for t in schedule.chain_span(c)))
            for c in schedule.chains]


def learn_behaviours(bmap: BehaviourMap, found: list, performed: list
                     ) -> BehaviourMap:
    """Teaches ``bmap`` each watched chain of ``performed``: of the chains
    each view in ``found`` (a list of views' chains, the trained ones)
    recalled overlapping it most, the sequence without a failed recall
    most of them agree on (the first view's on a tie)."""
    for c, span in performed:
        if not c.watched:
            continue
        seen = [chain for chains in found
                if (chain := _answering(chains, span)) is not None
                and -1 not in chain.classes]
        if seen:
            votes = Counter(chain.classes for chain in seen)
            best = max(votes, key=votes.__getitem__)
            bmap.partial_fit(next(ch for ch in seen if ch.classes == best),
                             c.behaviour)
    return bmap


def _answering(found: list, span) -> Chain | None:
    return most_overlapping(frames(*span), found,
                            lambda ch: frames(ch.first, ch.last))


def behaviour_row(bmap: BehaviourMap, found: list, performed: list, *,
                  trained: bool) -> dict:
    """One view's behaviours: of the chains performed after the watched
    ones, the behaviours named right, failed (named none) and wrong, and
    the chains that are no behaviour rejected."""
    tests = [(c, span) for c, span in performed if not c.watched]
    known = [(c, span) for c, span in tests if c.behaviour is not None]
    unknown = [(c, span) for c, span in tests if c.behaviour is None]
    confusion = {}

    def named(span):
        chain = _answering(found, span)
        return bmap.predict(chain) if chain is not None else None

    correct = failed = 0
    for c, span in known:
        name = named(span)
        correct += name == c.behaviour
        failed += name is None
        confusion.setdefault(c.behaviour, Counter())[name or "NONE"] += 1
    rejected = sum(named(span) is None for _, span in unknown)
    chains = [{"first": ch.first, "last": ch.last,
               "classes": list(ch.classes), "named": bmap.predict(ch)}
              for ch in found]
    return {"trained": trained, "trials": len(known), "correct": correct,
            "recognised_pct": 100.0 * correct / len(known) if known
            else None,
            "failed": failed, "wrong": len(known) - correct - failed,
            "unknown_trials": len(unknown), "unknown_rejected": rejected,
            "unknown_rejected_pct": 100.0 * rejected / len(unknown)
            if unknown else None,
            "chains": chains,
            "confusion": {name: dict(row) for name, row in confusion.items()}}


def behaviour_imitation(data, found: list, bmap: BehaviourMap,
                        performed: list, joints) -> list:
    """Each behaviour the self view named right, imitated: the observer's
    joints from the first primitive it played in the chain to the end of
    the last, against the partner's whole behaviour (joint RMS after
    DTW)."""
    records = data.pf_recalls["v0"]
    rows = []
    for c, span in performed:
        chain = _answering(found, span) if c.behaviour else None
        if c.watched or chain is None or bmap.predict(chain) != c.behaviour:
            continue
        played = [(start, n) for count, start, n, _ in data.played
                  if chain.first <= records[count - 1].first <= chain.last]
        if not played:
            continue
        stop = min(played[-1][0] + played[-1][1], len(data.q_observer))
        executed = data.q_observer[played[0][0]:stop, joints]
        demo = data.q_partner[span[0]:span[1] + 1, joints]
        if len(executed) >= 2:
            rows.append({"behaviour": c.behaviour, "played": len(played),
                         "rms_rad": aligned_rms(executed, demo)})
    return rows


def score_behaviours(data, schedule, scenario, trained: set, joints
                     ) -> dict | None:
    """The report's ``behaviours`` part of a recall of behaviours (None
    for a recall of primitives): the map learned, each view's row
    (``behaviour_row``), the trained and never-trained views' totals, and
    the self view's imitation of each behaviour it named right."""
    if not schedule.chains:
        return None
    fps = scenario.camera.fps
    bmap = BehaviourMap(max_gap_frames=int(round(
        scenario.recall.behaviours.chain_gap_s * fps)))
    performed = performed_chains(schedule, fps)
    found = {view: bmap.chains(recalled)
             for view, recalled in stream_recalls(data).items()}
    learn_behaviours(bmap, [found[v] for v in found if v in trained],
                     performed)
    per_view = {view: behaviour_row(bmap, chains, performed,
                                    trained=view in trained)
                for view, chains in found.items()}
    imitation = behaviour_imitation(data, found["v0"], bmap, performed,
                                    joints)
    rms = [row["rms_rad"] for row in imitation]
    return {"learned": sorted(bmap.behaviours_),
            "sequences": len(bmap.sequences_),
            "per_view": per_view,
            "trained": _pooled([r for r in per_view.values()
                                if r["trained"]]),
            "never_trained": _pooled([r for r in per_view.values()
                                      if not r["trained"]]),
            "imitation": {"joint_rmse_rad": mean_or_none(rms),
                          "max_rmse_rad": max(rms, default=None),
                          "behaviours": imitation}}


def _pooled(rows: list) -> dict | None:
    """The right and wrong shares of behaviours and the share of unknown
    chains rejected, over ``rows`` (None for no rows)."""
    if not rows:
        return None
    n = sum(r["trials"] for r in rows)
    u = sum(r["unknown_trials"] for r in rows)
    return {"views": len(rows), "trials": n,
            "recognised_pct": 100.0 * sum(r["correct"] for r in rows) / n
            if n else None,
            "wrong_pct": 100.0 * sum(r["wrong"] for r in rows) / n
            if n else None,
            "unknown_trials": u,
            "unknown_rejected_pct": 100.0 * sum(
                r["unknown_rejected"] for r in rows) / u if u else None}
