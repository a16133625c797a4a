"""Table 1: STSp's primitives against the joint-based truth."""

from __future__ import annotations

from mns_drake.outputs.scoring.metrics import segmentation_scores
from mns_drake.outputs.scoring.truth import mean
from mns_drake.perception.visibility import Visibility


def score_segmentation(stsp: dict, truth,
                       visibility: Visibility | None = None) -> dict:
    """Table 1: each view's found primitives (``stsp``: view -> its learned
    STSp channel) against the joint-based truth,
    per view and per action, for STSp and for the raw-difference baseline.
    ``visibility``: what each camera can see (``visibility``); each view's
    accuracies are also given over what it sees (``visible_*``): a start
    (end) counts unless the action is hidden from the view or the moving
    limb is hidden at that boundary."""
    hidden = visibility.hidden_actions() if visibility else {}
    boundaries = visibility.hidden_boundaries() if visibility else {}
    true_frames = [(g.start, g.end) for g in truth]
    labels = [g.label for g in truth]
    result = {"per_view": {}, "per_action": {}, "per_view_action": {},
              "hidden_actions": {view: sorted(set(hidden.get(view, ()))
                                              & set(labels))
                                 for view in stsp},
              "hidden_boundaries": {
                  view: {side: sorted(set(labels_) & set(labels))
                         for side, labels_ in boundaries[view].items()}
                  for view in stsp if view in boundaries},
              "baseline_raw_difference": {"per_view": {}}}
    per_action = {}
    for view, channel in stsp.items():
        for found, table in ((channel.segmenter_.segments_, result),
                             (channel.baseline_.segments_,
                              result["baseline_raw_difference"])):
            scores = segmentation_scores(true_frames, found)
            table["per_view"][view] = {
                "start_accuracy_pct": mean(scores["start_accuracy_pct"]),
                "end_accuracy_pct": mean(scores["end_accuracy_pct"]),
                "boundary_f1": scores["boundary_f1"],
                "precision": scores["precision"],
                "recall": scores["recall"],
                "mean_abs_error_frames": scores["mean_abs_error_frames"],
                "found": len(found), "true": len(true_frames)}
            hidden_at = result["hidden_boundaries"].get(view, {})
            for side in ("start", "end"):
                key = f"{side}_accuracy_pct"
                unseen = set(result["hidden_actions"][view]) | set(
                    hidden_at.get(side, ()))
                table["per_view"][view][f"visible_{key}"] = mean(
                    [a for a, label in zip(scores[key], labels)
                     if label not in unseen])
            if table is result:
                by_label = {}
                for label, s_acc, e_acc in zip(
                        labels, scores["start_accuracy_pct"],
                        scores["end_accuracy_pct"]):
                    by_label.setdefault(label, ([], []))
                    by_label[label][0].append(s_acc)
                    by_label[label][1].append(e_acc)
                    per_action.setdefault(label, ([], []))
                    per_action[label][0].append(s_acc)
                    per_action[label][1].append(e_acc)
                result["per_view_action"][view] = {
                    label: {"start_accuracy_pct": mean(s),
                            "end_accuracy_pct": mean(e)}
                    for label, (s, e) in by_label.items()}
    result["per_action"] = {
        label: {"start_accuracy_pct": mean(s), "end_accuracy_pct": mean(e)}
        for label, (s, e) in per_action.items()}
    return result
