"""How well each channel's part detector finds the partner's body parts,
and which channel the detectors would route each view to.

Measured offline, outside the model's path: after the recall phase the
partner is posed (kinematically) at its logged joint angles on ``samples``
frames spread over the phase; every perspective camera renders a depth and
a label image there. The detector of the channel that reads a view reads
its depth image as STSp does, and its parts' centroids are compared with
the label image's, in pixels, for each part both show
(``learning/body_part_detector.py``).

Routing (a diagnostic: the model still reads a view through the trained
channel nearest by declared pose, ``seen_through.feature_views``): every
channel's detector reads every view's depth images, and a view's
``routed_by_detectors`` is the channel whose detector's vote share
(``BodyPartDetector.confidence``) there is highest relative to that
detector's share on its own camera's images of the same frames
(docs/view_invariance.md, "What is left").
"""

from __future__ import annotations

import dataclasses

import numpy as np
from pydrake.systems.framework import DiagramBuilder

from mns_drake.body_parts import PARTS, part_centroids
from mns_drake.robot.darwin_op import NUM_JOINTS, rest_pose
from mns_drake.robot.scene import AddMirrorScene
from mns_drake.seen_through import feature_views


def detector_channels(learned) -> dict:
    """Trained view -> its STSp channel, of the channels with a fitted part
    detector."""
    return {view: channel for view, channel in learned.stsp.items()
            if getattr(channel, "part_detector", None) is not None
            and channel.part_detector.trees_ is not None}


@dataclasses.dataclass
class _Renders:
    """Depth and label images of the partner, per camera and frame."""
    depth: dict
    labels: dict
    part_labels: list


def _render_partner(scenario, views, q_partner, samples) -> _Renders:
    """The partner posed at ``q_partner``'s rows on ``samples`` frames,
    rendered by the perspective cameras ``views``."""
    builder = DiagramBuilder()
    scene = AddMirrorScene(
        builder, plant_config=scenario.plant, motion="kinematic", kp=1.0,
        kd=0.0, mirror_distance_m=scenario.robot.mirror_distance_m,
        demonstrator="partner", camera=scenario.camera,
        perspectives=[p for p in scenario.perspectives if p.name in views],
        urdf=scenario.robot.urdf or None, partner=scenario.recall.partner)
    observer = builder.ExportInput(scene.desired_state["observer"])
    partner = builder.ExportInput(scene.desired_state["partner"])
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    diagram.get_input_port(observer).FixValue(context, np.concatenate(
        [rest_pose(scenario.robot.head_tilt_rad), np.zeros(NUM_JOINTS)]))
    instance = scene.instances["partner"]
    renders = _Renders({v: [] for v in views}, {v: [] for v in views}, [
        int(scene.plant.GetBodyByName(p, instance).index()) for p in PARTS])

    def render(port):
        return np.array(port.Eval(port.get_system().GetMyContextFromRoot(
            context)).data)[..., 0]

    for frame in np.unique(np.linspace(0, len(q_partner) - 1,
                                       samples).astype(int)):
        diagram.get_input_port(partner).FixValue(context, np.concatenate(
            [q_partner[frame], np.zeros(NUM_JOINTS)]))
        for view in views:
            renders.depth[view].append(render(scene.depth_images[view]))
            renders.labels[view].append(render(scene.label_images[view]))
    return renders


def _centroid_errors(channel, renders: _Renders, view) -> dict:
    """``detector_accuracy``'s row of one view read by ``channel``."""
    errors = {p: [] for p in PARTS}
    found = []
    for depth, labels in zip(renders.depth[view], renders.labels[view]):
        truth = part_centroids(labels, renders.part_labels)
        if truth is None:
            continue
        seen = channel.part_centroids(depth)
        found.append(seen is not None)
        if seen is None:
            continue
        for k, part in enumerate(PARTS):
            if np.any(labels == renders.part_labels[k]):
                errors[part].append(float(np.hypot(*(seen[k] - truth[k]))))
    medians = {part: float(np.median(e)) for part, e in errors.items() if e}
    return {"frames": len(found),
            "found_pct": 100.0 * float(np.mean(found)) if found else 0.0,
            "centroid_error_px": medians,
            "mean_centroid_error_px": float(np.mean(list(medians.values())))
            if medians else float("nan")}


def detector_accuracy(scenario, learned, q_partner, *, samples: int = 40
                      ) -> dict:
    """Per perspective camera read through a part detector: the frames
    measured, the share in which the detector found the torso and the
    head (``found_pct``; only frames whose label image shows both count),
    the median centroid error of each part in pixels where both show it
    and their mean; the channel it is read through (``seen_through``)
    and the one the detectors' vote shares pick
    (``routed_by_detectors``). {} when no view reads a detector."""
    channels = detector_channels(learned)
    seen = feature_views(scenario)
    views = [p.name for p in scenario.perspectives if p.kind == "camera"
             and seen.get(p.name) in channels]
    if not views or len(q_partner) == 0:
        return {}
    # Every trained camera with a detector reads itself: it is a view.
    renders = _render_partner(scenario, views, q_partner, samples)
    share = {(view, k): np.mean([channel.part_detector.confidence(d)
                                 for d in renders.depth[view]])
             for view in views for k, channel in channels.items()}
    own = {k: share[k, k] for k in channels}
    rows = {}
    for view in views:
        rows[view] = _centroid_errors(channels[seen[view]], renders, view)
        rows[view]["seen_through"] = seen[view]
        rows[view]["routed_by_detectors"] = max(
            channels, key=lambda k: share[view, k] / max(own[k], 1e-9))
    return {"per_view": rows}
