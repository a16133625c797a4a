"""The command line: ``mns-drake run [SCENARIO.yaml ...] --out DIR``,
``mns-drake recall --model DIR/model.npz [SCENARIO.yaml ...] --out DIR2``
and the commands beside them (``mns-drake --help`` lists them).

``main()`` only parses arguments and delegates. Bad input (an unknown or
out-of-range scenario field, a missing file) prints one line naming the
field or file and exits with status 2, before any output is written.
"""

from __future__ import annotations

import argparse
import contextlib
import functools
import importlib
import json
import os
import signal
import sys
import threading

from mns_drake.persistence import (
    ModelFileError,
    OutputError,
    check_out_dir,
    load_model,
)
from mns_drake.plugins.registry import BlockError, load_plugins
from mns_drake.scenario import ScenarioError, load_scenario


def _plugin_option(command) -> None:
    command.add_argument(
        "--plugin", action="append", default=[], metavar="MODULE",
        help="a module (a .py file or a module name) that registers "
             "blocks (mns_drake.plugins.registry); repeatable")


def _add_run_and_recall(commands) -> None:
    """``run`` and ``recall``: a whole run, or its recall on a saved model."""
    run = commands.add_parser(
        "run", help="learn (babbling, association), recall, and write the "
                    "report")
    recall = commands.add_parser(
        "recall", help="the recall phase alone, on a saved model")
    recall.add_argument("--model", required=True, metavar="DIR/model.npz",
                        help="a model written by 'mns-drake run'")
    for command, base in ((run, "the built-in default scenario"),
                          (recall, "the model's scenario")):
        command.add_argument(
            "scenarios", nargs="*", metavar="SCENARIO.yaml",
            help=f"scenario files, each laid over the ones before; none = "
                 f"{base}")
        command.add_argument("--out", default="out", metavar="DIR",
                             help="output folder (default: %(default)s)")
        command.add_argument("--set", dest="overrides", metavar="YAML",
                             help="YAML laid over the scenario files, e.g. "
                                  "'{random_seed: 3}'")
        command.add_argument("--meshcat", action="store_true",
                             help="show the scene live in Meshcat (and "
                                  "simulate in real time)")
        command.add_argument("--meshcat-host", default="localhost",
                             help="interface Meshcat binds to (default: "
                                  "%(default)s; '*' is every interface)")
        command.add_argument("--meshcat-port", type=int, default=None)
        command.add_argument("--quiet", action="store_true",
                             help="no progress bar")
        _shard_options(command)
        _plugin_option(command)


def _add_views(commands) -> None:
    """``views``: the view-tuning curve of a saved model."""
    views = commands.add_parser(
        "views", help="the view-tuning curve of a saved model: recall from "
                      "cameras all round the demonstrator, and sweeps of "
                      "elevation, distance and roll")
    views.add_argument("--model", required=True, metavar="DIR/model.npz",
                       help="a model written by 'mns-drake run'")
    views.add_argument("scenarios", nargs="*", metavar="SCENARIO.yaml",
                       help="scenario files laid over the model's own "
                            "(e.g. a new recall schedule)")
    views.add_argument("--out", default="views", metavar="DIR",
                       help="output folder (default: %(default)s)")
    views.add_argument("--set", dest="overrides", metavar="YAML",
                       help="YAML laid over the scenario files")
    views.add_argument("--step", type=float, default=7.5, metavar="DEG",
                       help="azimuth step of the ring (default: "
                            "%(default)s)")
    views.add_argument("--around", metavar="VIEW",
                       help="the trained camera the elevation, distance "
                            "and roll sweeps are around (default: the "
                            "first at the ring's elevation)")
    views.add_argument("--batch", type=int, default=24, metavar="N",
                       help="at most N cameras per simulated diagram "
                            "(default: %(default)s; the batches are spread "
                            "over the workers)")
    views.add_argument("--quiet", action="store_true",
                       help="no progress lines")
    _shard_options(views)
    _plugin_option(views)


def _add_replay(commands) -> None:
    """``replay``: a run's recall decided again."""
    replay = commands.add_parser(
        "replay", help="PF's and STSa's recall of a run decided again on "
                       "its logged streams, under other recall tests "
                       "(seconds, nothing simulated)")
    replay.add_argument("run", metavar="RUN_DIR",
                        help="a folder of 'mns-drake run' or 'recall' "
                             "(report.json, signals.npz)")
    replay.add_argument("scenarios", nargs="*", metavar="SCENARIO.yaml",
                        help="scenario files laid over the run's (pf's "
                             "and stsa's fields only)")
    replay.add_argument("--set", dest="overrides", metavar="YAML",
                        help="YAML laid over them, e.g. '{stsa: "
                             "{new_direction_path_vigilance: 0.7}}'")
    replay.add_argument("--model", metavar="DIR/model.npz",
                        help="the model it recalled with (default: "
                             "RUN_DIR/model.npz, or the model a recall "
                             "folder's report names); refused if it is "
                             "not the one the report's model_sha256 names")
    replay.add_argument("--out", metavar="FILE.json",
                        help="also write the per-view rows, the noisy "
                             "copies' recall and every recall there")


def _add_the_rest(commands) -> None:
    """``compare``, ``sweep``, ``tune``, ``diagrams`` and ``plot``."""
    compare = commands.add_parser(
        "compare", help="the headline numbers of runs (or of sweeps: each "
                        "variant's means over seeds) side by side")
    compare.add_argument("runs", nargs="+", metavar="RUN_OR_SWEEP_DIR")
    sweep = commands.add_parser(
        "sweep", help="every variant of a sweep file at every seed, as "
                      "tasks on Dask; means and intervals over seeds")
    tune = commands.add_parser(
        "tune", help="Optuna over scenario fields, its trials as tasks on "
                     "Dask (runs, or replays of saved runs for the recall "
                     "tests); resumes the study kept in --out")
    for command, what in ((sweep, "SWEEP.yaml"), (tune, "TUNE.yaml")):
        command.add_argument("file", metavar=what)
        command.add_argument("--out", required=True, metavar="DIR",
                             help="output folder (its runs are kept: a "
                                  "rerun skips the complete ones)")
        command.add_argument("--workers", type=int, metavar="N",
                             help="local worker processes (default: one "
                                  "per core)")
        command.add_argument("--scheduler", metavar="ADDRESS",
                             help="an existing Dask scheduler, e.g. "
                                  "tcp://HOST:8786, instead of a local "
                                  "cluster")
        command.add_argument("--quiet", action="store_true",
                             help="no progress bar")
        _plugin_option(command)
    tune.add_argument("--trials", type=int, metavar="N",
                      help="trials in all (default: the tune file's)")
    diagrams = commands.add_parser(
        "diagrams", help="write the block diagrams of every scenario in "
                         "scenarios/ into diagrams/")
    diagrams.add_argument("--check", action="store_true",
                          help="only list those out of date (exit 1 if "
                               "any)")
    plot = commands.add_parser(
        "plot", help="draw a run's logged signals against time")
    plot.add_argument("run", metavar="RUN_DIR")
    plot.add_argument("signals", nargs="+", metavar="AREA.PORT",
                      help="e.g. stsp_v0.significance_ratio f5.node_count")
    plot.add_argument("--phase", choices=("babbling", "association",
                                          "recall"),
                      help="default: each signal's first phase")
    plot.add_argument("--out", metavar="FILE.png",
                      help="default: RUN_DIR/figures/plot_PHASE.png")


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="mns-drake",
        description="A computational mirror neuron system on a simulated "
                    "DARwIn-OP (Dawood & Loo, PLOS ONE 2016) in Drake.")
    commands = parser.add_subparsers(dest="command", required=True)
    for add in (_add_run_and_recall, _add_views, _add_replay,
                _add_the_rest):
        add(commands)
    return parser

_QUIET_TRACKER = "ignore::UserWarning:multiprocessing.resource_tracker"


def _refused(message) -> int:
    """Says why a command was refused, on one line; its exit status."""
    print(f"mns-drake: error: {message}", file=sys.stderr)
    return 2


def main(argv=None) -> int:
    args = _parser().parse_args(argv)
    out = getattr(args, "out", None)
    message = "mns-drake: interrupted" + (
        f"; '{out}' holds what was written before" if out else "")
    # Signal handlers belong to the main thread (main() may run in another).
    handle = threading.current_thread() is threading.main_thread()
    if handle:
        # Imported now: a Ctrl-C while the run imports it left the
        # handler a module half imported.
        importlib.import_module("psutil")
        # For the resource tracker, which is started with this process's
        # warning options: after a Ctrl-C (_leave) it unlinks what the
        # killed workers held, and its warning about that is no news.
        if _QUIET_TRACKER not in sys.warnoptions:
            sys.warnoptions.append(_QUIET_TRACKER)
    previous = signal.signal(signal.SIGINT, functools.partial(
        _interrupted, message)) if handle else None
    try:
        return _main(args)
    except KeyboardInterrupt:
        # Every file is written atomically: what an interrupted run leaves
        # is whole, and a model file from before is as it was.
        if handle:
            # Interrupted before it had children, it may have some now (a
            # Dask cluster half started), and leaving through the
            # interpreter's exit let one of them end it with -SIGINT
            # instead of 130 (once, under load).
            _leave(message)
        print(message, file=sys.stderr)
        return 130
    finally:
        if handle:
            signal.signal(signal.SIGINT, previous)


def _interrupted(message, signum, frame):
    """Ctrl-C. With child processes (a Dask cluster's workers, the virtual
    display) they are killed and the run leaves at once: interrupted while
    it starts or stops, Dask's cluster swallowed the KeyboardInterrupt (a
    quick run ran on) or printed its own tracebacks. Files are written
    atomically, so nothing written before is lost; the temporary file of a
    write under way stays (hidden, beside its target)."""
    import psutil
    if not psutil.Process().children(recursive=True):
        raise KeyboardInterrupt
    _leave(message)


def _leave(message):
    """Kills every child process and exits 130 at once. The children are
    stopped before any is killed: killed one by one, a worker's death
    made multiprocessing's resource tracker print tracebacks. They are
    listed again until no new one appears (a stopped process forks no
    more). The resource tracker itself is left to end on its own, as it
    does once every process that holds its pipe is gone (unlinking what
    they leaked): killed, it was relaunched by whatever still ran (a
    thread of this process starting a worker), and the new one printed
    a traceback for each resource it had not seen registered."""
    import psutil
    sys.stdout.flush()
    from multiprocessing import resource_tracker
    # Private, but the only record of which child it is.
    tracker = getattr(getattr(resource_tracker, "_resource_tracker", None),
                      "_pid", None)
    me, stopped = psutil.Process(), {}
    while True:
        try:
            new = [c for c in me.children(recursive=True)
                   if c.pid not in stopped and c.pid != tracker]
        except psutil.Error:
            new = []
        if not new:
            break
        for child in new:
            with contextlib.suppress(psutil.Error):
                child.suspend()
            stopped[child.pid] = child
    for child in stopped.values():
        with contextlib.suppress(psutil.Error):
            child.kill()
    sys.stderr.write(f"\n{message}\n")
    sys.stderr.flush()
    os._exit(130)


def _main(args) -> int:
    if args.command == "diagrams":
        from mns_drake.diagram.drawings import render_diagrams
        changed = render_diagrams(check=args.check)
        for path in changed:
            print(f"{'out of date' if args.check else 'wrote'}: {path}")
        return 1 if args.check and changed else 0
    if args.command == "plot":
        from mns_drake.outputs.signals import plot_signals
        try:
            print(plot_signals(args.run, args.signals, phase=args.phase,
                               out=args.out))
        except (FileNotFoundError, KeyError, ValueError) as e:
            message = e.args[0] if isinstance(e, KeyError) else e
            return _refused(message)
        return 0
    if args.command == "compare":
        from mns_drake.outputs.compare import compare_runs
        try:
            print(compare_runs(args.runs), end="")
        except (FileNotFoundError, ValueError) as e:
            return _refused(e)
        return 0
    if args.command == "replay":
        return _replay(args)
    if args.command in ("sweep", "tune"):
        return _sweep_or_tune(args)
    try:
        load_plugins(args.plugin)
        check_out_dir(args.out, make=False)
        base = None
        if args.command in ("recall", "views"):
            _, scenario_yaml = load_model(args.model)
            base = (f"model file '{args.model}' (its scenario)",
                    scenario_yaml)
        scenario = load_scenario(args.scenarios, overrides=args.overrides,
                                 base=base)
        # Imported late: loading the scenario is enough to reject bad input.
        from mns_drake.pipeline import experiment, saved_model, simulation
        if args.command in ("recall", "views"):
            learned, _, _ = saved_model.load_learned(args.model)
            saved_model.check_fits(scenario, learned)
        if args.workers < 1:
            raise ScenarioError(f"--workers {args.workers} must be >= 1")
    except (ScenarioError, ModelFileError, OutputError, BlockError) as e:
        return _refused(e)
    if args.command == "views":
        return _views(args, scenario)
    meshcat = simulation.make_meshcat(args.meshcat_host, args.meshcat_port)
    if args.meshcat:
        print(f"Meshcat: {meshcat.web_url()}", file=sys.stderr)
    options = dict(scenario=scenario, out_dir=args.out, meshcat=meshcat,
                   realtime_rate=1.0 if args.meshcat else 0.0,
                   progress=not args.quiet, workers=args.workers,
                   scheduler=args.scheduler, plugins=args.plugin)
    try:
        if args.command == "run":
            report = experiment.run(**options)
        else:
            report = experiment.recall_only(model_path=args.model, **options)
    except (ScenarioError, OutputError, BlockError) as e:
        # Found while building a phase's diagram (a log_signals pattern
        # that matches no port of an area, a plugin block that breaks its
        # contract), before it is simulated.
        return _refused(e)
    except (OSError, TimeoutError) as e:
        return _scheduler_failed(args, e)
    print(json.dumps({"out": args.out, "timing": report["timing"]}))
    return 0


def _scheduler_failed(args, error) -> int:
    """An OS error or timeout with ``--scheduler``: most often the
    scheduler unreachable, said in one line (exit 2); without, raised."""
    if not args.scheduler:
        raise error
    return _refused(f"--scheduler {args.scheduler}: {error}")


def _shard_options(command) -> None:
    command.add_argument(
        "--workers", type=int, metavar="N", default=os.cpu_count() or 1,
        help="worker processes the phases are sharded over "
             "(a local Dask cluster; default: the machine's cores, "
             "%(default)s; 1: one process)")
    command.add_argument(
        "--scheduler", metavar="ADDRESS",
        help="a Dask scheduler to shard the phases on instead "
             "(tcp://HOST:8786; the output folder must be shared)")


def _views(args, scenario) -> int:
    from mns_drake.pipeline.view_tuning import view_tuning
    if not 0 < args.step <= 90 or not 360 / args.step == round(
            360 / args.step):
        return _refused(f"--step {args.step:g} must divide 360 "
                        "degrees and be at most 90")
    if args.batch < 1:
        return _refused(f"--batch {args.batch} must be >= 1")
    try:
        result = view_tuning(model_path=args.model, scenario=scenario,
                             out_dir=args.out, step_deg=args.step,
                             around=args.around, batch=args.batch,
                             progress=not args.quiet, workers=args.workers,
                             scheduler=args.scheduler, plugins=args.plugin)
    except ValueError as e:
        return _refused(e)
    except (OSError, TimeoutError) as e:
        return _scheduler_failed(args, e)
    print(json.dumps({"out": args.out,
                      "half_max_width_deg": result["half_max_width_deg"],
                      "mean_half_max_width_deg":
                          result["mean_half_max_width_deg"],
                      "wall_s": round(result["wall_s"], 1)}))
    return 0



def _replay(args) -> int:
    from mns_drake.persistence import check_out_file, write_atomically
    from mns_drake.pipeline.replay import replay_recall, replay_table
    try:
        if args.out:
            check_out_file(args.out)
        result = replay_recall(args.run, args.scenarios,
                               overrides=args.overrides,
                               model_path=args.model)
    except (ScenarioError, ModelFileError, OutputError) as e:
        return _refused(e)
    print(replay_table(result), end="")
    if args.out:
        write_atomically(args.out, json.dumps(result, indent=1).encode())
    return 0


def _sweep_or_tune(args) -> int:
    from mns_drake.sweeps.schema import load_sweep, load_tune, replay_runs
    try:
        load_plugins(args.plugin)
        check_out_dir(args.out, make=False)
        if args.workers is not None and args.workers < 1:
            raise ScenarioError(f"--workers {args.workers} must be >= 1")
        if getattr(args, "trials", None) is not None and args.trials < 1:
            raise ScenarioError(f"--trials {args.trials} must be >= 1")
        spec = (load_sweep if args.command == "sweep" else load_tune)(
            args.file)
        if args.command == "tune" and spec.replay:
            replay_runs(spec, f"tune file '{args.file}'")
    except (ScenarioError, OutputError, BlockError) as e:
        return _refused(e)
    options = dict(workers=args.workers, scheduler=args.scheduler,
                   progress=not args.quiet, plugins=args.plugin)
    from mns_drake.sweeps.sweep import run_sweep
    from mns_drake.sweeps.tune import ObjectiveError, run_tune
    try:
        if args.command == "sweep":
            body = run_sweep(spec, args.out, **options)
            print(json.dumps({"out": args.out, **body["counts"],
                              "wall_s": round(body["wall_s"], 1)}))
            return 1 if body["counts"]["failed"] else 0
        body = run_tune(spec, args.out, trials=args.trials,
                        where=f"tune file '{args.file}'", **options)
    except ObjectiveError as e:
        return _refused(f"tune file '{args.file}': {e}")
    except ScenarioError as e:
        # A replay tune's runs refusing its values (a field of the model).
        return _refused(e)
    except (OSError, TimeoutError) as e:
        # An unreachable scheduler, most often.
        where = f"--scheduler {args.scheduler}" if args.scheduler else \
            "the local cluster"
        return _refused(f"{where}: {e}")
    print(json.dumps({"out": args.out, "best_value": body["best_value"],
                      "trials": body["complete_trials"],
                      "wall_s": round(body["wall_s"], 1)}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
