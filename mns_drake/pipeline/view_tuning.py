"""``mns-drake views``: the view-tuning curve of a saved model.

The recall phase of a saved model, run for cameras all round the
demonstrator (every ``step_deg`` of azimuth at the trained elevation) and
for sweeps of elevation, distance and roll around one trained view; each
camera is a view never trained, read as any such view is (through its
nearest trained view's STSp, then STSa and AIP). Per view the 24
primitives' outcomes are counted apart: right, wrong (another primitive)
and failed (an explicit "not known"). The half-maximum width is, around
each trained camera of the ring, the span of azimuth over which recall
stays at or above half its value at the camera (Perrett et al. 1991
measured 45-70 degrees for most head-view cells of the macaque STS).

Views are simulated in batches (at most ``batch`` cameras a diagram),
each batch one recall phase with every trained camera, so that a long
sweep does not hold every camera in one diagram; the batches are spread
over the workers of a Dask cluster (``--workers``, ``--scheduler``).
"""

from __future__ import annotations

import dataclasses
import json
import pathlib
import tempfile
import time

import numpy as np

from mns_drake.distributed.tasks import failure
from mns_drake.persistence import write_atomically
from mns_drake.robot.cameras import view_direction
from mns_drake.scenario import Perspective, Scenario

SWEEPS = ("azimuth", "elevation", "distance", "roll")
# Offsets of the sweeps around the chosen trained view.
ELEVATION_OFFSETS_DEG = (-30, -20, -15, -10, 10, 15, 20, 30)
DISTANCE_FACTORS = (0.6, 0.75, 0.9, 1.1, 1.3, 1.5)
ROLL_OFFSETS_DEG = (-20, -15, -10, -5, 5, 10, 15, 20)


def angle_between(p: Perspective, q: Perspective) -> float:
    """Degrees between two perspectives' viewing directions."""
    c = view_direction(p.azimuth_deg, p.elevation_deg) @ view_direction(
        q.azimuth_deg, q.elevation_deg)
    return float(np.degrees(np.arccos(np.clip(c, -1.0, 1.0))))


def trained_cameras(scenario: Scenario) -> list[Perspective]:
    return [p for p in scenario.perspectives
            if p.trained and p.kind == "camera"]


def tuning_views(scenario: Scenario, *, step_deg: float = 7.5,
                 around: str | None = None) -> tuple:
    """([(sweep, value, Perspective)] of every view of the tuning curve,
    the trained camera the sweeps are around, the ring's elevation).

    The ring is at the elevation most trained cameras share, every
    ``step_deg`` and at each trained camera on it; the sweeps of
    elevation, distance and roll are around ``around`` (default the
    first trained camera at that elevation)."""
    trained = trained_cameras(scenario)
    if not trained:
        raise ValueError("the model has no trained perspective camera")
    elevations = [p.elevation_deg for p in trained]
    ring_el = max(set(elevations), key=elevations.count)
    if around is None:
        centre = next(p for p in trained if p.elevation_deg == ring_el)
    else:
        matches = [p for p in trained if p.name == around]
        if not matches:
            raise ValueError(
                f"--around '{around}' is not a trained camera (trained: "
                f"{', '.join(p.name for p in trained)})")
        centre = matches[0]
    views = []
    # The ring passes through every trained camera on it.
    ring = sorted(set(np.arange(0.0, 360.0, step_deg).tolist()) | {
        float(p.azimuth_deg % 360) for p in trained
        if p.elevation_deg == ring_el and p.distance_m == centre.distance_m
        and p.roll_deg == 0.0})
    for az in ring:
        views.append(("azimuth", float(az), Perspective(
            azimuth_deg=float(az), elevation_deg=ring_el,
            distance_m=centre.distance_m)))
    for d in ELEVATION_OFFSETS_DEG:
        el = centre.elevation_deg + d
        if -60 <= el <= 80:
            views.append(("elevation", float(el), dataclasses.replace(
                centre, elevation_deg=float(el))))
    for f in DISTANCE_FACTORS:
        views.append(("distance", float(f), dataclasses.replace(
            centre, distance_m=centre.distance_m * f)))
    for r in ROLL_OFFSETS_DEG:
        views.append(("roll", float(centre.roll_deg + r), dataclasses.replace(
            centre, roll_deg=float(centre.roll_deg + r))))
    named = []
    for i, (sweep, value, p) in enumerate(views):
        named.append((sweep, value, dataclasses.replace(
            p, name=f"t{i:03d}", trained=False)))
    return named, centre, ring_el


def _same_pose(p: Perspective, q: Perspective) -> bool:
    return (abs((p.azimuth_deg - q.azimuth_deg + 180) % 360 - 180) < 1e-6
            and abs(p.elevation_deg - q.elevation_deg) < 1e-6
            and abs(p.distance_m - q.distance_m) < 1e-6
            and abs(p.roll_deg - q.roll_deg) < 1e-6)


def half_max_width(azimuths, recall, centre_deg: float,
                   seen_through=None) -> float:
    """The span of azimuth (deg) around ``centre_deg`` over which ``recall``
    (on a ring of ``azimuths``, in any order and spacing) stays at or above
    half its value there, the crossings interpolated linearly; 360 if it
    never falls that low. With ``seen_through`` (each azimuth's STSp), the
    span is the centre's channel's alone: it ends half way to the first
    view another channel reads, as a view-tuned unit's tuning is its own
    (two trained cameras' spans that touch are not one)."""
    order = np.argsort(np.mod(azimuths, 360.0))
    az = np.mod(np.asarray(azimuths, float), 360.0)[order]
    r = np.asarray(recall, float)[order]
    n = len(az)
    channel = None if seen_through is None else \
        [seen_through[i] for i in order]
    k = int(np.argmin(np.abs((az - centre_deg + 180) % 360 - 180)))
    half = r[k] / 2
    if r[k] <= 0:
        return 0.0
    width = 0.0
    for sign in (1, -1):
        span = 0.0
        for j in range(1, n):
            i, i_next = (k + sign * (j - 1)) % n, (k + sign * j) % n
            gap = (sign * (az[i_next] - az[i])) % 360.0
            # The span ends where recall falls below half, or half way to
            # a view another channel reads, whichever comes first.
            ends = []
            if r[i_next] < half:
                ends.append(gap * (r[i] - half) / (r[i] - r[i_next]))
            if channel is not None and channel[i_next] != channel[k]:
                ends.append(gap / 2)
            if ends:
                span += min(ends)
                break
            span += gap
        else:
            return 360.0
        width += span
    return float(min(width, 360.0))


def view_tuning(*, model_path, scenario: Scenario, out_dir,
                step_deg: float = 7.5, around: str | None = None,
                batch: int = 24, progress: bool = False, workers: int = 1,
                scheduler: str | None = None, plugins=()) -> dict:
    """Runs the tuning views on the model at ``model_path`` (``scenario``
    is the model's, with any files laid over it) and writes
    ``view_tuning.json``, ``view_tuning.md`` and
    ``figures/view_tuning.png`` into ``out_dir``; returns the result.
    The batches are recalls of their own, spread over ``workers`` (or
    the cluster at ``scheduler``): the same result but for ``wall_s``."""
    # Imported here: the command line checks its input before pydrake.
    from mns_drake.outputs.figures import view_tuning_figure
    from mns_drake.pipeline.saved_model import check_fits, load_learned

    t0 = time.perf_counter()
    learned, names, _ = load_learned(model_path)
    check_fits(scenario, learned)
    if learned.stsa is None:
        raise ValueError("the model was learned without STSa: views other "
                         "than the self view cannot be recalled")
    trained = [dataclasses.replace(p, trained=True)
               for p in scenario.perspectives
               if p.trained and p.name in learned.stsp]
    scenario = dataclasses.replace(scenario, perspectives=trained)
    views, centre, ring_el = tuning_views(scenario, step_deg=step_deg,
                                          around=around)
    out_dir = pathlib.Path(out_dir)
    (out_dir / "figures").mkdir(parents=True, exist_ok=True)
    # A view at a trained camera's pose is that camera.
    own = {}
    for _, _, p in views:
        match = next((q for q in trained if _same_pose(p, q)), None)
        if match is not None:
            own[p.name] = match.name
    recall = _recall_views(
        [p for _, _, p in views if p.name not in own], scenario, trained,
        model_path, (learned, names), batch=batch, progress=progress,
        workers=workers, scheduler=scheduler, plugins=plugins)
    rows = _rows(views, centre, own, trained, recall)
    widths = _widths(rows["azimuth"], trained, ring_el, centre)
    result = {
        "model": str(model_path), "step_deg": step_deg,
        "ring_elevation_deg": ring_el, "around": centre.name,
        "trained": [{"view": q.name, "azimuth_deg": q.azimuth_deg,
                     "elevation_deg": q.elevation_deg,
                     "distance_m": q.distance_m, "roll_deg": q.roll_deg}
                    for q in trained],
        "sweeps": rows,
        # Apart from the cameras' widths: a camera may be named "mean".
        "half_max_width_deg": widths,
        "mean_half_max_width_deg": float(np.mean(list(widths.values())))
        if widths else None,
        "wall_s": time.perf_counter() - t0}
    write_atomically(out_dir / "view_tuning.json",
                     json.dumps(result, indent=1).encode())
    write_atomically(out_dir / "view_tuning.md",
                     tuning_markdown(result).encode())
    view_tuning_figure(out_dir / "figures" / "view_tuning.png", result)
    return result


def _batches(to_run: list, batch: int, n_workers: int) -> list:
    """At most ``batch`` cameras a diagram, in a multiple of the workers'
    number of batches of near-equal size: each batch pays the plant's and
    the trained cameras' fixed cost once."""
    n = len(to_run)
    n_batches = -(-n // batch) if n else 0
    n_batches = -(-n_batches // n_workers) * n_workers
    cut = np.linspace(0, n, n_batches + 1).round().astype(int)
    return [to_run[a:b] for a, b in zip(cut[:-1], cut[1:]) if b > a]


def _recall_views(to_run, scenario, trained, model_path, loaded, *, batch,
                  progress, workers, scheduler, plugins) -> dict:
    """View -> its recall table, ``to_run`` recalled in batches beside the
    trained cameras (on the workers, or here)."""
    from pydrake.common.yaml import yaml_dump_typed

    from mns_drake.distributed import shards
    from mns_drake.distributed.cluster import map_tasks
    from mns_drake.plugins.registry import plugin_paths

    recall = {}
    # Noise is another question: only the clean streams.
    quiet = dataclasses.replace(scenario.recall, salt_pepper=[0.0])
    with shards.engine(workers=workers, scheduler=scheduler) as client:
        batches = _batches(to_run, batch, 1 if client is None
                           else shards.n_shards(client))
        jobs = [(yaml_dump_typed(dataclasses.replace(
            scenario, perspectives=trained + part, recall=quiet)),
            str(model_path), plugin_paths(plugins)) for part in batches]
        if client is None:
            done = ((i, _recall_batch(*job, loaded=loaded))
                    for i, job in enumerate(jobs))
        else:
            done = map_tasks(client, _recall_batch, jobs,
                             key_prefix="views-batch")
        for k, (i, result) in enumerate(done):
            if not result["ok"]:
                raise RuntimeError(f"views batch {i} failed: "
                                   f"{result['error']}")
            recall.update(result["per_view"])
            if progress:
                print(f"views: {k + 1} of {len(batches)} batches done "
                      f"({len(to_run)} cameras)", flush=True)
    return recall


def _rows(views, centre, own, trained, recall) -> dict:
    """Sweep -> its rows (one per camera, in order of the swept value)."""
    rows = {sweep: [] for sweep in SWEEPS}
    # The sweeps pass through the trained camera they are around.
    views = views + [(sweep, value, dataclasses.replace(centre, trained=False))
                     for sweep, value in (
                         ("elevation", centre.elevation_deg),
                         ("distance", 1.0), ("roll", centre.roll_deg))]
    own = {**own, centre.name: centre.name}
    # The trained views a view may be read through (the head camera's v0
    # looks from azimuth 0, elevation 0).
    cameras = {q.name: q for q in trained}
    cameras["v0"] = Perspective(name="v0", azimuth_deg=0.0,
                                elevation_deg=0.0)
    for sweep, value, p in views:
        table = recall[own.get(p.name, p.name)]
        nearest = cameras[table.get("seen_through", own.get(p.name,
                                                            p.name))]
        wrong = table["trials"] - table["correct"] - table["failed"]
        rows[sweep].append({
            "view": own.get(p.name, p.name), "value": value,
            "azimuth_deg": p.azimuth_deg, "elevation_deg": p.elevation_deg,
            "distance_m": p.distance_m, "roll_deg": p.roll_deg,
            "trained": p.name in own, "seen_through": nearest.name,
            "angle_to_seen_through_deg": angle_between(p, nearest),
            "trials": table["trials"], "correct": table["correct"],
            "wrong": wrong, "failed": table["failed"],
            "recall_pct": table["recall_rate_pct"],
            "wrong_pct": 100.0 * wrong / max(table["trials"], 1)})
    for sweep in SWEEPS:
        rows[sweep].sort(key=lambda r: r["value"])
    return rows


def _widths(ring, trained, ring_el, centre) -> dict:
    """Trained camera on the ring -> the half-maximum width of recall
    about it."""
    on_ring = [q for q in trained if abs(q.elevation_deg - ring_el) < 1e-6
               and abs(q.distance_m - centre.distance_m) < 1e-6
               and abs(q.roll_deg) < 1e-6]
    return {q.name: half_max_width([r["value"] for r in ring],
                                   [r["recall_pct"] for r in ring],
                                   q.azimuth_deg,
                                   [r["seen_through"] for r in ring])
            for q in on_ring}


def _recall_batch(scenario_yaml: str, model_path: str, plugins, *,
                  loaded=None) -> dict:
    """One batch of views recalled in one process (on a worker, after
    importing ``plugins``; on the model ``loaded`` already, else the one at
    ``model_path``): its per-view recall, or the one-line error it failed
    with."""
    from mns_drake.pipeline.experiment import run_recall
    from mns_drake.pipeline.saved_model import load_learned
    from mns_drake.plugins.registry import load_plugins
    from mns_drake.scenario import load_scenario

    try:
        load_plugins(plugins)
        scenario = load_scenario(extra=[("the views' scenario",
                                         scenario_yaml)])
        learned, names = loaded or load_learned(model_path)[:2]
        with tempfile.TemporaryDirectory() as scratch:
            result = run_recall(scenario=scenario, learned=learned,
                                class_names=names, out_dir=scratch)
        return {"ok": True, "per_view": result["recall"]["per_view"]}
    except Exception as e:      # noqa: BLE001 - reported to the caller
        return failure(e)


def tuning_markdown(result: dict) -> str:
    """The tuning curve as tables a person reads."""
    units = {"azimuth": "azimuth (deg)", "elevation": "elevation (deg)",
             "distance": "distance (m)", "roll": "roll (deg)"}
    lines = [f"# View tuning of {result['model']}", "",
             "Trained cameras: " + ", ".join(
                 f"{t['view']} ({t['azimuth_deg']:g}, "
                 f"{t['elevation_deg']:g})" for t in result["trained"]),
             "", "Half-maximum width of recall around each trained camera "
             f"of the ring (elevation {result['ring_elevation_deg']:g}): "
             + ", ".join(f"{k} {v:.1f} deg" for k, v in
                         result["half_max_width_deg"].items()
                         if v is not None)
             + (f"; mean {result['mean_half_max_width_deg']:.1f} deg"
                if result["mean_half_max_width_deg"] is not None else ""),
             ""]
    for sweep in SWEEPS:
        rows = result["sweeps"][sweep]
        if not rows:
            continue
        title = sweep if sweep == "azimuth" else \
            f"{sweep} around {result['around']}"
        lines += [f"## {title}", "",
                  f"| {units[sweep]} | view | seen through (deg away) | "
                  "right | wrong | failed | recall % |",
                  "|---|---|---|---|---|---|---|"]
        for r in rows:
            value = f"{r['distance_m']:.2f}" if sweep == "distance" else \
                f"{r['value']:g}"
            mark = " (trained)" if r["trained"] else ""
            lines.append(
                f"| {value} | {r['view']}{mark} | {r['seen_through']} "
                f"({r['angle_to_seen_through_deg']:.1f}) | {r['correct']} | "
                f"{r['wrong']} | {r['failed']} | {r['recall_pct']:.1f} |")
        lines.append("")
    lines.append(f"Wall time: {result['wall_s']:.0f} s.")
    return "\n".join(lines) + "\n"
