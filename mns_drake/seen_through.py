"""Which trained STSp sees each camera, and how STSa tests what it recalls.

A trained camera has its own STSp channel; a camera never trained is seen
through the channel of the trained perspective nearest in direction
(``feature_views``). How the camera relates to that channel (its own or
a rolled copy of it, the same direction at another distance or roll, or
another direction) sets
STSa's recall tests for its stream (``stsa_tests``;
docs/view_invariance.md, "Recall tests"); ``stsa_streams`` gives STSa's
streams with their tests and ``pf_streams`` PF's (the self view and its
noisy copies), for the diagram and for replaying a run's recall
(``mns_drake/replay.py``).
"""

from __future__ import annotations

import numpy as np

from mns_drake.areas.visual_memory import Stream
from mns_drake.scenario import Perspective, Scenario

# A noisy stream's features cut by the clean self view's segments (a PF
# stream beside the stream cut by its own).
CLEAN_CUT = "_clean_cut"


def clean_cut(stream: str) -> str:
    return stream + CLEAN_CUT


def feature_views(scenario: Scenario) -> dict:
    """View -> the trained view whose STSp sees it: itself if trained,
    else the trained perspective nearest in direction (the head camera
    looks from azimuth 0, elevation 0; an image-rotation view is nearest
    the trained one of closest roll)."""
    def direction(p):
        az, el = np.radians(p.azimuth_deg), np.radians(p.elevation_deg)
        return np.array([np.cos(el) * np.cos(az), np.cos(el) * np.sin(az),
                         np.sin(el)])

    head = Perspective(name="v0", azimuth_deg=0.0, elevation_deg=0.0)
    trained = [head] + [p for p in scenario.perspectives if p.trained]
    result = {"v0": "v0"}
    for p in scenario.perspectives:
        if p.trained:
            result[p.name] = p.name
        elif p.kind == "image_rotation":
            rotations = [q for q in trained if q.kind == "image_rotation"]
            result[p.name] = min(
                rotations + [head],
                key=lambda q: abs((q.roll_deg - p.roll_deg + 180) % 360
                                  - 180)).name
        else:
            cameras = [q for q in trained if q.kind == "camera"]
            result[p.name] = max(
                cameras, key=lambda q: direction(q) @ direction(p)).name
    return result


def stsa_tests(scenario: Scenario, seen_through: dict) -> dict:
    """View -> the recall tests of its STSa stream (the keywords
    ``end_vigilance``, ``path_vigilance``, ``fallback_end_vigilance`` and
    ``retry`` of
    ``visual_memory.Stream``), by how the camera relates to the STSp it
    is seen through (``scenario.stsa``'s recall tests): its own, or with
    ``rolled_view_as_own`` a perspective camera where it is, only rolled
    (body framing turns the demonstrator upright: measured, the rolled
    camera's known primitives end as close to their classes as the
    camera's own, the never-learned ones do not); another in the same
    direction (azimuth and elevation; an image rotation is the head
    camera's), whose view-tolerant classes are held to a stricter end test
    than its own (``same_direction_tolerant_end_vigilance``: framing
    makes it nearly the trained camera, and those classes, learned over a
    range of viewpoints, take more for what they know); or another direction,
    whose looser end tests past the first let only
    ``new_direction_loose_ends`` of the two end frames pass them alone (a
    pair for ``LeftToRightHMM.resonance``). A camera's own
    classes get a second try with one loose end and a path test
    (``own_view_loose_end_vigilance``), and what they answer is checked
    against its view-tolerant class of the same motor class
    (``own_view_tolerant_end_vigilance``)."""
    c = scenario.stsa
    by_name = {p.name: p for p in scenario.perspectives}

    def direction(view):
        p = by_name.get(view)
        if p is None or p.kind == "image_rotation":
            return (0.0, 0.0)
        return (p.azimuth_deg % 360.0, p.elevation_deg)

    def rolled_copy(view, seen):
        p, q = by_name.get(view), by_name.get(seen)
        return (c.rolled_view_as_own and p is not None and q is not None
                and p.kind == q.kind == "camera"
                and np.allclose(direction(view), direction(seen))
                and np.isclose(p.distance_m, q.distance_m))

    path = c.known_view_path_vigilance or None
    own = c.own_view_end_vigilance
    retry = ((own, c.own_view_loose_end_vigilance),
             c.own_view_loose_path_vigilance or None) \
        if c.own_view_loose_end_vigilance else None
    check = c.own_view_tolerant_end_vigilance or None
    tests = {}
    for view, seen in seen_through.items():
        if view == seen or rolled_copy(view, seen):
            tests[view] = dict(end_vigilance=(own,), path_vigilance=path,
                               retry=retry, fallback_check_vigilance=check)
        elif np.allclose(direction(view), direction(seen)):
            tolerant = c.same_direction_tolerant_end_vigilance
            tests[view] = dict(end_vigilance=(), path_vigilance=path,
                               fallback_end_vigilance=(tolerant,)
                               if tolerant else None)
        else:
            ends = tuple(c.new_direction_end_vigilance)
            if c.new_direction_loose_ends == 1:
                ends = ends[:1] + tuple((ends[0], rho) for rho in ends[1:])
            tests[view] = dict(
                end_vigilance=ends,
                path_vigilance=c.new_direction_path_vigilance or None)
    return tests


def stsa_streams(scenario: Scenario, views, tolerant) -> list:
    """STSa's ``visual_memory.Stream``s of ``views``, each with its
    ``stsa_tests``; a view in ``tolerant`` (its STSp has view-tolerant
    features) is memorized in both sets, and what its own classes do not
    recall its view-tolerant ones may (a stream ``<view>_tolerant`` that
    only answers as the view's fallback)."""
    seen_through = feature_views(scenario)
    tests = stsa_tests(scenario, seen_through)
    streams = []
    for v in views:
        if v in tolerant:
            streams += [
                Stream(v, seen_through[v], fallback=f"{v}_tolerant",
                       **tests[v]),
                Stream(f"{v}_tolerant", f"{seen_through[v]}_tolerant",
                       n_features=scenario.viewpoint_variety.components(
                           scenario.stsp),
                       fallback_only=True)]
        else:
            streams.append(Stream(v, seen_through[v], **tests[v]))
    return streams


def pf_streams(scenario: Scenario, noisy) -> list:
    """PF's ``visual_memory.Stream``s: the self view, each noisy copy of
    it in ``noisy`` cut by its own STSp, and the same copy cut by the
    clean self view's segments (Fig 15's diagnostic, ``clean_cut``); each
    with PF's path test."""
    path = scenario.pf.path_vigilance or None
    return [Stream(name, "v0", path_vigilance=path) for name in
            ["v0"] + list(noisy) + [clean_cut(name) for name in noisy]]


def pf_feature_stream(stream: str) -> str:
    """The STSp stream whose slow features PF's ``stream`` reads."""
    return stream.removesuffix(CLEAN_CUT)


def pf_segment_stream(stream: str) -> str:
    """The STSp stream whose segments cut PF's ``stream``."""
    return "v0" if stream.endswith(CLEAN_CUT) else stream
