"""Which trained STSp sees each camera as declared, and how STSa tests
what it recalls.

A trained camera has its own STSp channel; the oracle route of a camera
never trained is the channel of the trained perspective nearest in
declared direction (``feature_views``; ``recall.routing: declared``; the
model's own route is measured from pixels, ``perception/routing.py``).
Whether a camera is read through its own channel or another's sets
STSa's recall tests for its stream (``stsa_tests``;
docs/view_invariance.md, "Recall tests"); ``stsa_streams`` gives STSa's
streams with their tests and ``pf_streams`` PF's (the self view and its
noisy copies), for the diagram and for replaying a run's recall
(``mns_drake/pipeline/replay.py``).
"""

from __future__ import annotations

from mns_drake.areas.visual_memory import Stream
from mns_drake.robot.cameras import view_direction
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
        return view_direction(p.azimuth_deg, p.elevation_deg)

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
    ``end_vigilance``, ``path_vigilance``, ``fallback_check_vigilance`` and
    ``retry`` of ``visual_memory.Stream``), by whether the view is read
    through its own channel (``seen_through``: view -> channel), nothing
    else (docs/view_invariance.md, "Recall tests"). Its own: both end
    frames of a class at ``own_view_end_vigilance``, its path at
    ``known_view_path_vigilance``, a second try with one loose end and a
    path test (``own_view_loose_end_vigilance``), and what its own classes
    answer checked against its view-tolerant class of the same motor class
    (``own_view_tolerant_end_vigilance``). Another's: the first end at
    ``new_direction_end_vigilance[0]``, the looser ones past it for
    ``new_direction_loose_ends`` of the two end frames alone (a pair for
    ``LeftToRightHMM.resonance``), and its path at
    ``new_direction_path_vigilance``."""
    c = scenario.stsa
    path = c.known_view_path_vigilance or None
    own = c.own_view_end_vigilance
    retry = ((own, c.own_view_loose_end_vigilance),
             c.own_view_loose_path_vigilance or None) \
        if c.own_view_loose_end_vigilance else None
    check = c.own_view_tolerant_end_vigilance or None
    ends = tuple(c.new_direction_end_vigilance)
    if c.new_direction_loose_ends == 1:
        ends = ends[:1] + tuple((ends[0], rho) for rho in ends[1:])
    another = dict(end_vigilance=ends,
                   path_vigilance=c.new_direction_path_vigilance or None)
    return {view: dict(end_vigilance=(own,), path_vigilance=path,
                       retry=retry, fallback_check_vigilance=check)
            if view == seen else dict(another)
            for view, seen in seen_through.items()}


def stsa_streams(scenario: Scenario, views, tolerant,
                 seen_through: dict) -> list:
    """STSa's ``visual_memory.Stream``s of ``views``, each read through
    ``seen_through``'s channel with its ``stsa_tests``; a view in
    ``tolerant`` (its STSp has view-tolerant features) is memorized in
    both sets, and what its own classes do not recall its view-tolerant
    ones may (a stream ``<view>_tolerant`` that only answers as the view's
    fallback)."""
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
                       fallback_only=True, features_from=v,
                       segments_from=v)]
        else:
            streams.append(Stream(v, seen_through[v], **tests[v]))
    return streams


def pf_streams(scenario: Scenario, noisy) -> list:
    """PF's ``visual_memory.Stream``s: the self view, each noisy copy of
    it in ``noisy`` cut by its own STSp, and the same copy cut by the
    clean self view's segments (Fig 15's diagnostic, ``clean_cut``); each
    with PF's path test."""
    path = scenario.pf.path_vigilance or None
    return [Stream(name, "v0", path_vigilance=path)
            for name in ["v0", *noisy]] + [
        Stream(clean_cut(name), "v0", path_vigilance=path,
               features_from=name, segments_from="v0") for name in noisy]
