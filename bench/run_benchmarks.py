"""The performance figures of issue #8 in one table.

    python bench/run_benchmarks.py [--scenario quick|default] [--frames N]
                                   [--full-run]

Targets are ratios measured side by side in one process (these machines
are noisy):

- brain overhead: the babbling phase with every area (and the loggers of
  the scenario's signals), over the same diagram with the areas replaced
  by sinks that only grab each camera's frame (plant + cameras), the two
  advanced in turns of 5 simulated seconds in one process. Target <= 1.5.
- real time: simulated over wall seconds of that babbling phase with all
  its cameras (target >= 1.0); with --full-run also the whole `mns-drake
  run` (default scenario: target under 10 minutes).
- Inc-KSFA: per-frame cost at frame N (default 50,000) over that at frame
  1,000 (target <= 1.2, state bounded), and a batch kernel SFA refit on
  5,000 frames over one incremental update at frame 5,000 (target >=
  100).
- TGAR-HMM: a full Baum-Welch refit with hmmlearn (same number of states,
  all sequences) over one incremental update (reported).
- floor (``--only floor``): each phase's diagram with sinks for areas,
  over the phase's whole schedule, with its cameras and with none (the
  plant alone), one process; from them the floor of the whole run on N
  workers, plant + cameras / N (every shard simulates the plant; the
  cameras divide among the shards at best). No brain can make a run
  faster than that.
- shards (issue #18, ``--only shards``, on ``--model`` or a model the
  scenario's run writes first): the recall phase in one process and
  sharded over ``--workers`` (default 2), one after the other (target
  >= 1.7 for 2), the same of the babbling and association phases
  (reported); the fixed cost every shard pays (plant, partner, the self
  view, F5 and PF: a shard of no views), and from it the recall phase
  projected on N workers, fixed + (one process - fixed) / N. With
  --full-run also the whole run, 1 worker then ``--workers`` (target >=
  1.5).
- views (``--only views``, on ``--model`` or the scenario's run's): the
  view-tuning curve (``mns-drake views``, ring step ``--views-step``) in
  one process and over ``--workers``, one after the other (reported; the
  two curves must be equal).

Everything runs with BLAS on one thread, as ``simulation.simulate`` does.
"""

from __future__ import annotations

import argparse
import contextlib
import pathlib
import sys
import tempfile
import time

import numpy as np
from pydrake.common.value import Value
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder, LeafSystem
from pydrake.systems.sensors import ImageRgba8U

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))

from bench_inc_ksfa import frames  # noqa: E402

from mns_drake.areas.stsp import make_channel  # noqa: E402
from mns_drake.diagram.build import BuildMnsDiagram  # noqa: E402
from mns_drake.learning.batch_sfa import batch_kernel_sfa  # noqa: E402
from mns_drake.learning.tgar_hmm import TGARHMM  # noqa: E402
from mns_drake.pipeline import experiment, saved_model, simulation  # noqa: E402
from mns_drake.robot.scene import AddMirrorScene, MotorBabbling  # noqa: E402
from mns_drake.scenario import STSpConfig, load_scenario  # noqa: E402

ROOT = pathlib.Path(__file__).resolve().parents[1]


class CameraSink(LeafSystem):
    """Grabs each camera's frame at the camera rate, and nothing else."""

    def __init__(self, n, width, height, period):
        super().__init__()
        for i in range(n):
            self.DeclareAbstractInputPort(f"image_{i}",
                                          Value(ImageRgba8U(width, height)))
        self.DeclarePeriodicPublishEvent(period, 0.0, self._grab)

    def _grab(self, context):
        for i in range(self.num_input_ports()):
            self.get_input_port(i).Eval(context)


def sinks_simulator(scenario, schedule, phase="babbling",
                    cameras=True) -> Simulator:
    """The diagram of ``phase`` with the areas replaced by sinks (plant and
    the phase's cameras only: those it renders, the moving ones of
    viewpoint variety included; none if not ``cameras``), posed where
    ``schedule`` starts."""
    builder = DiagramBuilder()
    r = scenario.robot
    seen = [p for p in scenario.perspectives
            if p.trained or phase == "recall"]
    actor = "partner" if phase == "recall" else "observer"
    scene = AddMirrorScene(
        builder, plant_config=scenario.plant, motion=r.motion, kp=r.kp,
        kd=r.kd, mirror_distance_m=r.mirror_distance_m,
        demonstrator="twin" if actor == "observer" else "partner",
        camera=scenario.camera, perspectives=seen if cameras else [],
        moving=[p.name for p in seen if p.trained and p.kind == "camera"]
        if cameras and scenario.viewpoint_variety.active(phase) else (),
        variety=scenario.viewpoint_variety,
        seed=[scenario.random_seed, 4, 0])
    babbling = builder.AddSystem(MotorBabbling(schedule))
    builder.Connect(babbling.get_output_port(), scene.desired_state[actor])
    c = scenario.camera
    ports = [*scene.cameras.values(), *scene.moving_cameras.values()] \
        if cameras else []
    sink = builder.AddSystem(CameraSink(len(ports), c.width, c.height,
                                        1.0 / c.fps))
    for i, port in enumerate(ports):
        builder.Connect(port, sink.get_input_port(i))
    simulator = Simulator(builder.Build())
    simulation.pose_robots(scene, simulator.get_mutable_context(), schedule,
                           phase)
    return simulator


def floor_walls(scenario) -> dict:
    """Phase -> (wall s of the sinks diagram, wall s of the plant alone,
    simulated s) over the phase's whole schedule, one process: what any
    run of the scenario pays whatever its brain costs (the recall phase's
    noise streams render nothing more)."""
    walls = {}
    for phase in ("babbling", "association", "recall"):
        schedule = simulation.phase_schedule(scenario, phase)
        walls[phase] = []
        for cameras in (True, False):
            simulator = sinks_simulator(scenario, schedule, phase, cameras)
            simulator.Initialize()
            t0 = time.perf_counter()
            simulator.AdvanceTo(schedule.end_time)
            walls[phase].append(time.perf_counter() - t0)
        walls[phase].append(schedule.end_time)
    return walls


def babbling_wall_times(scenario, slice_s=5.0):
    """(wall s with every area, wall s with sinks, simulated s) of the
    babbling phase. The two diagrams live in one process and advance in
    turns of ``slice_s`` simulated seconds, so that a disturbance of the
    machine falls on both alike: on these machines one run of the sinks
    diagram alone took anywhere from 66 to 97 s."""
    schedule = simulation.phase_schedule(scenario, "babbling")
    simulators = {
        "sinks": sinks_simulator(scenario, schedule),
        "full": simulation.make_simulator(BuildMnsDiagram(
            scenario=scenario, schedule=schedule))}
    wall = dict.fromkeys(simulators, 0.0)
    for simulator in simulators.values():
        simulator.Initialize()
    t = 0.0
    while t < schedule.end_time:
        t = min(schedule.end_time, t + slice_s)
        for name, simulator in simulators.items():
            t0 = time.perf_counter()
            simulator.AdvanceTo(t)
            wall[name] += time.perf_counter() - t0
    return wall["full"], wall["sinks"], schedule.end_time


def inc_ksfa_scaling(n_frames):
    """(ms a frame at 1,000, at n_frames, at 5,000; state MB at 1,000 and
    at n_frames; batch refit s on 5,000 frames)."""
    channel = make_channel(STSpConfig())
    rng = np.random.default_rng(0)
    times, sizes, kept = np.zeros(n_frames), {}, []
    for i, x in enumerate(frames(n_frames, rng)):
        if i < 5_000:
            kept.append(x)
        t0 = time.perf_counter()
        channel.step(x)
        times[i] = time.perf_counter() - t0
        if i + 1 in (1_000, n_frames):
            sizes[i + 1] = channel.model.state_nbytes() / 1e6

    def around(k):
        return 1e3 * times[max(0, k - 250):k + 250].mean()

    config = STSpConfig()
    t0 = time.perf_counter()
    batch_kernel_sfa(np.array(kept), config.features.gamma,
                     config.n_components, config.whiten_tol)
    batch = time.perf_counter() - t0
    return (around(1_000), 1e3 * times[-500:].mean(), around(5_000),
            sizes[1_000], sizes[n_frames], batch)


def tgar_hmm_against_hmmlearn(n_sequences=20):
    """(ms of TGAR-HMM's update on the last sequence, ms of an hmmlearn
    refit on all of them with the same number of states, states)."""
    from hmmlearn.hmm import GaussianHMM
    rng = np.random.default_rng(0)
    sequences = []
    for _ in range(n_sequences):
        n = int(rng.integers(30, 61))
        s = np.linspace(0, 1, n)[:, None]
        s = s * s * (3 - 2 * s)
        sequences.append(s * np.array([1.5, 0.3, -0.8, 0.4, 0.6, 1.2])
                         + rng.normal(0, 0.01, (n, 6)))
    model = TGARHMM(covariance_floor=1e-3)
    for O in sequences[:-1]:
        model.partial_fit(O)
    t0 = time.perf_counter()
    model.partial_fit(sequences[-1])
    incremental = time.perf_counter() - t0
    hmm = GaussianHMM(n_components=model.n_states_, covariance_type="diag",
                      min_covar=1e-4, n_iter=20, random_state=0)
    t0 = time.perf_counter()
    hmm.fit(np.vstack(sequences), [len(O) for O in sequences])
    refit = time.perf_counter() - t0
    return 1e3 * incremental, 1e3 * refit, model.n_states_


def recall_walls(scenario, model_path, workers: int) -> dict:
    """Wall s of the recall phase on ``model_path``: one process,
    ``workers`` shards, and one shard of no views (the fixed cost)."""
    from pydrake.common.yaml import yaml_dump_typed

    from mns_drake.diagram.phase_types import Shard
    from mns_drake.distributed import shards
    walls = {}
    for name, n in (("one process", 1), ("sharded", workers)):
        with tempfile.TemporaryDirectory() as out:
            t0 = time.perf_counter()
            experiment.recall_only(model_path=model_path, scenario=scenario,
                                   out_dir=out, workers=n)
            walls[name] = time.perf_counter() - t0
    fixed = shards.simulate_shard("recall", yaml_dump_typed(scenario),
                                  Shard(), model_path=str(model_path))
    walls["fixed"] = fixed["wall_s"]
    return walls


def babbling_walls(scenario, workers: int) -> dict:
    """Wall s of the babbling phase: one process, then sharded over
    ``workers`` (the cluster started before the clock)."""
    from mns_drake.distributed import shards
    walls = {}
    for name, n in (("one process", 1), ("sharded", workers)):
        with shards.engine(workers=n) as client:
            t0 = time.perf_counter()
            experiment.run_babbling(scenario=scenario, client=client)
            walls[name] = time.perf_counter() - t0
    return walls


def association_walls(scenario, model_path, workers: int) -> dict:
    """Wall s of the association phase on the STSp and F5 of
    ``model_path``: one process, then sharded over ``workers`` (the
    cluster started before the clock; the pathways' replay included)."""
    from mns_drake.diagram.phase_types import Learned
    from mns_drake.distributed import shards
    saved, _, _ = saved_model.load_learned(model_path)
    learned = Learned(stsp=saved.stsp, f5=saved.f5)
    walls = {}
    for name, n in (("one process", 1), ("sharded", workers)):
        with shards.engine(workers=n) as client:
            t0 = time.perf_counter()
            experiment.run_association(scenario=scenario, learned=learned,
                                       client=client)
            walls[name] = time.perf_counter() - t0
    return walls


def views_walls(model_path, workers: int, step_deg: float) -> dict:
    """Wall s of the view-tuning curve of ``model_path`` (its own
    scenario): one process, then over ``workers``; raises if the two
    curves differ."""
    from mns_drake.persistence import load_model
    from mns_drake.pipeline.view_tuning import view_tuning
    _, yaml_text = load_model(model_path)
    scenario = load_scenario(base=("the model's scenario", yaml_text))
    walls, curves = {}, []
    for name, n in (("one process", 1), ("sharded", workers)):
        with tempfile.TemporaryDirectory() as out:
            t0 = time.perf_counter()
            curve = view_tuning(model_path=model_path, scenario=scenario,
                                out_dir=out, step_deg=step_deg, workers=n)
            walls[name] = time.perf_counter() - t0
        del curve["wall_s"]
        curves.append(curve)
    if curves[0] != curves[1]:
        raise AssertionError("the curve over the workers differs from the "
                             "one process's")
    walls["views"] = sum(len(r) for r in curves[0]["sweeps"].values())
    return walls


def main(argv=None):
    # Everything timed runs as a simulation does: BLAS on one thread.
    with simulation.single_threaded_blas():
        _main(argv)


def _main(argv=None):
    with contextlib.ExitStack() as scratch:
        _benchmarks(argv, scratch)


def _benchmarks(argv, scratch: contextlib.ExitStack):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenario", choices=("quick", "default"),
                        default="default")
    parser.add_argument("--frames", type=int, default=50_000)
    parser.add_argument("--full-run", action="store_true")
    parser.add_argument("--only", choices=("scenario", "floor", "inc_ksfa",
                                           "tgar_hmm", "shards", "views"),
                        help="one group of rows")
    parser.add_argument("--model",
                        help="model.npz for the shards and views rows")
    parser.add_argument("--views-step", type=float, default=7.5,
                        help="the views row's ring step (deg)")
    parser.add_argument("--workers", type=int, default=2)
    args = parser.parse_args(argv)
    files = [ROOT / "scenarios" / "quick.yaml"] if args.scenario == "quick" \
        else []
    scenario = load_scenario(files)
    print(f"| benchmark ({args.scenario} scenario) | measured | target | "
          "met |")
    print("|---|---|---|---|", flush=True)

    saved = {}

    def model():
        """``--model``, or the model a run of the scenario writes (once)."""
        if args.model is not None:
            return args.model
        if "path" not in saved:
            out = scratch.enter_context(tempfile.TemporaryDirectory())
            experiment.run(scenario=scenario, out_dir=out)
            saved["path"] = pathlib.Path(out) / "model.npz"
        return saved["path"]

    def row(name, value, target, met):
        print(f"| {name} | {value} | {target} | {'yes' if met else 'NO'} |",
              flush=True)

    if args.only in (None, "scenario"):
        full, sinks, sim_s = babbling_wall_times(scenario)
        row("brain overhead (babbling, all areas / sinks)",
            f"{full / sinks:.2f} ({full:.0f} s / {sinks:.0f} s)", "<= 1.5",
            full / sinks <= 1.5)
        row("real time (babbling, sim s / wall s)",
            f"{sim_s / full:.2f} ({sim_s:.0f} s in {full:.0f} s)", ">= 1.0",
            sim_s / full >= 1.0)
        if args.full_run:
            t0 = time.perf_counter()
            with tempfile.TemporaryDirectory() as out:
                experiment.run(scenario=scenario, out_dir=out)
            wall = time.perf_counter() - t0
            row(f"whole run ({args.scenario})", f"{wall:.0f} s", "< 600 s",
                wall < 600)
    if args.only in (None, "floor"):
        floor = floor_walls(scenario)
        for phase, (sinks, plant, sim_s) in floor.items():
            row(f"{phase}: plant and cameras / plant alone ({sim_s:.0f} "
                "simulated s)", f"{sinks:.0f} s / {plant:.0f} s",
                "(reported)", True)
        sinks, plant = (sum(f[i] for f in floor.values()) for i in (0, 1))
        for k in (1, args.workers):
            # Every shard pays the plant; the cameras divide at best.
            row(f"whole run's floor on {k} worker{'s' * (k > 1)} "
                f"(plant + cameras / {k})",
                f"{plant + (sinks - plant) / k:.0f} s", "(reported)", True)
    if args.only in (None, "shards"):
        walls = recall_walls(scenario, model(), args.workers)
        association = association_walls(scenario, model(), args.workers)
        one, many, fixed = (walls[k] for k in ("one process", "sharded",
                                               "fixed"))
        n = args.workers
        babbling = babbling_walls(scenario, n)
        b1, bn = babbling["one process"], babbling["sharded"]
        row(f"babbling phase, 1 / {n} workers",
            f"{b1 / bn:.2f}x ({b1:.0f} s / {bn:.0f} s)", "(reported)", True)
        a1, an = association["one process"], association["sharded"]
        row(f"association phase, 1 / {n} workers",
            f"{a1 / an:.2f}x ({a1:.0f} s / {an:.0f} s)", "(reported)", True)
        row(f"recall phase, 1 / {n} workers",
            f"{one / many:.2f}x ({one:.0f} s / {many:.0f} s)",
            ">= 1.7" if n == 2 else "(reported)", one / many >= 1.7)
        row("recall fixed cost (plant, self view, F5, PF: a shard of no "
            "views)", f"{fixed:.0f} s", "(reported)", True)
        for k in (2, 4, 8, 16):
            row(f"recall phase projected on {k} workers",
                f"{fixed + (one - fixed) / k:.0f} s", "(reported)", True)
        if args.full_run:
            run_walls = {}
            for k in (1, n):
                with tempfile.TemporaryDirectory() as out:
                    t0 = time.perf_counter()
                    experiment.run(scenario=scenario, out_dir=out,
                                   workers=k)
                    run_walls[k] = time.perf_counter() - t0
            row(f"whole run, 1 / {n} workers",
                f"{run_walls[1] / run_walls[n]:.2f}x ({run_walls[1]:.0f} s "
                f"/ {run_walls[n]:.0f} s)", ">= 1.5",
                run_walls[1] / run_walls[n] >= 1.5)
    if args.only in (None, "views"):
        walls = views_walls(model(), args.workers, args.views_step)
        v1, vn = walls["one process"], walls["sharded"]
        row(f"view-tuning curve ({walls['views']} views), 1 / "
            f"{args.workers} workers",
            f"{v1 / vn:.2f}x ({v1:.0f} s / {vn:.0f} s)", "(reported)", True)
    if args.only in (None, "inc_ksfa"):
        early, late, at5k, mb1k, mbn, batch = inc_ksfa_scaling(args.frames)
        row(f"Inc-KSFA ms/frame at {args.frames:,} / at 1,000",
            f"{late / early:.2f} ({late:.3f} / {early:.3f} ms)", "<= 1.2",
            late / early <= 1.2)
        row("Inc-KSFA state MB at 1,000 and at the end",
            f"{mb1k:.2f}, {mbn:.2f}", "bounded", mbn <= 1.05 * mb1k)
        row("batch kernel SFA refit (5,000 frames) / one update",
            f"{1e3 * batch / at5k:.0f}x ({batch:.1f} s / {at5k:.3f} ms)",
            ">= 100", 1e3 * batch / at5k >= 100)
    if args.only in (None, "tgar_hmm"):
        inc, refit, states = tgar_hmm_against_hmmlearn()
        row(f"hmmlearn refit / TGAR-HMM update ({states} states)",
            f"{refit / inc:.0f}x ({refit:.0f} ms / {inc:.1f} ms)",
            "(reported)", True)


if __name__ == "__main__":
    main()
