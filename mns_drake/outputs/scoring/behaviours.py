"""Behaviours recognised and imitated, from a recall of behaviours.

The brain's behaviour level (areas/behaviours.py) cut each view's recalls
into chains and learned each watched chain as the behaviour the teacher
named, or named it (``RecallData.behaviour_chains``). A performed chain is
answered by the chain the view found that overlaps it most: a behaviour is
right when named by its name; a chain that is no behaviour is rejected
when named none.
"""

from __future__ import annotations

from collections import Counter

from mns_drake.intervals import frames, most_overlapping
from mns_drake.learning.behaviour_map import Named, imitated
from mns_drake.outputs.scoring.metrics import aligned_rms
from mns_drake.outputs.scoring.truth import mean_or_none


def performed_chains(schedule, fps: float) -> list:
    """(``ScheduledChain``, (first, last) frames) of each chain the
    partner performed."""
    return [(c, tuple(int(round(t * fps)) for t in schedule.chain_span(c)))
            for c in schedule.chains]


def learned_behaviours(found: list) -> list:
    """The behaviours a view learned (of its ``Named`` chains, those that
    taught its map)."""
    return sorted({n.behaviour for n in found if n.learned})


def _answering(found: list, span) -> Named | None:
    return most_overlapping(frames(*span), found,
                            lambda n: frames(n.chain.first, n.chain.last))


def _named(found: list, span) -> str | None:
    """What the view named the chain performed over ``span`` (None: no
    behaviour, or no chain found there, or the teacher's chain)."""
    answer = _answering(found, span)
    return None if answer is None or answer.taught else answer.behaviour


def behaviour_row(found: list, performed: list, *, trained: bool) -> dict:
    """One view's behaviours (``found``: its ``Named`` chains): of the
    chains performed after the watched ones, the behaviours named right,
    failed (named none) and wrong, and the chains that are no behaviour
    rejected."""
    tests = [(c, span) for c, span in performed if not c.watched]
    known = [(c, span) for c, span in tests if c.behaviour is not None]
    unknown = [(c, span) for c, span in tests if c.behaviour is None]
    confusion = {}
    correct = failed = 0
    for c, span in known:
        name = _named(found, span)
        correct += name == c.behaviour
        failed += name is None
        confusion.setdefault(c.behaviour, Counter())[name or "NONE"] += 1
    rejected = sum(_named(found, span) is None for _, span in unknown)
    chains = [{"first": n.chain.first, "last": n.chain.last,
               "classes": list(n.chain.classes), "named": n.behaviour,
               "taught": n.taught, "learned": n.learned} for n in found]
    return {"trained": trained, "learned": learned_behaviours(found),
            "trials": len(known), "correct": correct,
            "recognised_pct": 100.0 * correct / len(known) if known
            else None,
            "failed": failed, "wrong": len(known) - correct - failed,
            "unknown_trials": len(unknown), "unknown_rejected": rejected,
            "unknown_rejected_pct": 100.0 * rejected / len(unknown)
            if unknown else None,
            "chains": chains,
            "confusion": {name: dict(row) for name, row in confusion.items()}}


def behaviour_imitation(data, found: list, performed: list, joints) -> list:
    """Each behaviour the self view (its ``Named`` chains ``found``) named
    right, imitated: F5's playback of it as one movement (``played_
    sequences``, the n-th for the n-th behaviour named) in the observer's
    joints, against the partner's whole behaviour (joint RMS after
    DTW)."""
    named = imitated(found)
    played = {count: (start, n) for count, start, n, _ in
              data.played_sequences}
    rows = []
    for c, span in performed:
        answer = _answering(found, span) if c.behaviour else None
        if c.watched or answer is None or answer.taught \
                or answer.behaviour != c.behaviour:
            continue
        count = next(i for i, n in enumerate(named, 1) if n is answer)
        if count not in played:
            continue
        start, n = played[count]
        executed = data.q_observer[start:start + n, joints]
        demo = data.q_partner[span[0]:span[1] + 1, joints]
        if len(executed) >= 2:
            rows.append({"behaviour": c.behaviour,
                         "played": len(answer.sequence),
                         "rms_rad": aligned_rms(executed, demo)})
    return rows


def score_behaviours(data, schedule, scenario, trained: set, joints
                     ) -> dict | None:
    """The report's ``behaviours`` part of a recall of behaviours (None
    for a recall of primitives): the behaviours learned, each view's row
    (``behaviour_row``), the trained and never-trained views' totals, and
    the self view's imitation of each behaviour it named right."""
    if not schedule.chains or data.behaviour_chains is None:
        return None
    performed = performed_chains(schedule, scenario.camera.fps)
    found = {v: data.behaviour_chains[v] for v in data.views
             if v in data.behaviour_chains}
    per_view = {view: behaviour_row(chains, performed,
                                    trained=view in trained)
                for view, chains in found.items()}
    imitation = behaviour_imitation(data, found["v0"], performed, joints)
    rms = [row["rms_rad"] for row in imitation]
    return {"learned": sorted({b for row in per_view.values()
                               for b in row["learned"]}),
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
