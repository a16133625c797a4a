"""How well each channel's part detector finds the partner's body parts.

Measured offline, outside the model's path: after the recall phase the
partner is posed (kinematically) at its logged joint angles on ``samples``
frames spread over the phase; every perspective camera renders a depth and
a label image there. The detector of the channel that reads a view reads
its depth image as STSp does, and its parts' centroids are compared with
the label image's, in pixels, for each part both show
(``learning/body_part_detector.py``).

The channel that reads a view is the one the recall routed it to
(``mns_drake/perception/routing.py``).
"""

from __future__ import annotations

import dataclasses

import numpy as np
from pydrake.systems.framework import DiagramBuilder

from mns_drake.perception.body_parts import PARTS, part_centroids
from mns_drake.perception.routing import detector_channels, partner_scene
from mns_drake.robot.darwin_op import NUM_JOINTS, rest_pose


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
    scene, observer, partner = partner_scene(builder, scenario, views)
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


def detector_accuracy(scenario, learned, q_partner, seen_through: dict, *,
                      samples: int = 40) -> dict:
    """Per perspective camera read through a part detector (the channel
    ``seen_through`` names, view -> channel): the frames measured, the
    share in which the detector found the torso and the head
    (``found_pct``; only frames whose label image shows both count), the
    median centroid error of each part in pixels where both show it and
    their mean, and that channel (``seen_through``). {} when no view reads
    a detector."""
    channels = detector_channels(learned)
    views = [p.name for p in scenario.perspectives if p.kind == "camera"
             and seen_through.get(p.name) in channels]
    if not views or len(q_partner) == 0:
        return {}
    renders = _render_partner(scenario, views, q_partner, samples)
    rows = {}
    for view in views:
        rows[view] = _centroid_errors(channels[seen_through[view]], renders,
                                      view)
        rows[view]["seen_through"] = seen_through[view]
    return {"per_view": rows}
