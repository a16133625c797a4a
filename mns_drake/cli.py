"""The command line: ``mns-drake run [SCENARIO.yaml ...] --out DIR`` and
``mns-drake recall --model DIR/model.npz [SCENARIO.yaml ...] --out DIR2``.

``main()`` only parses arguments and delegates. Bad input (an unknown or
out-of-range scenario field, a missing file) prints one line naming the
field or file and exits with status 2, before any output is written.
"""

from __future__ import annotations

import argparse
import json
import sys

from mns_drake.persistence import ModelFileError, load_model
from mns_drake.scenario import ScenarioError, load_scenario


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="mns-drake",
        description="A computational mirror neuron system on a simulated "
                    "DARwIn-OP (Dawood & Loo, PLOS ONE 2016) in Drake.")
    commands = parser.add_subparsers(dest="command", required=True)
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
    return parser


def main(argv=None) -> int:
    args = _parser().parse_args(argv)
    try:
        base = None
        if args.command == "recall":
            _, scenario_yaml = load_model(args.model)
            base = (f"{args.model} (its scenario)", scenario_yaml)
        scenario = load_scenario(args.scenarios, overrides=args.overrides,
                                 base=base)
    except (ScenarioError, ModelFileError) as e:
        print(f"mns-drake: error: {e}", file=sys.stderr)
        return 2
    # Imported late: loading the scenario is enough to reject bad input.
    from mns_drake import experiment
    meshcat = experiment.make_meshcat(args.meshcat_host, args.meshcat_port)
    if args.meshcat:
        print(f"Meshcat: {meshcat.web_url()}", file=sys.stderr)
    options = dict(scenario=scenario, out_dir=args.out, meshcat=meshcat,
                   realtime_rate=1.0 if args.meshcat else 0.0,
                   progress=not args.quiet)
    if args.command == "run":
        report = experiment.run(**options)
    else:
        try:
            report = experiment.recall_only(model_path=args.model, **options)
        except ModelFileError as e:
            print(f"mns-drake: error: {e}", file=sys.stderr)
            return 2
    print(json.dumps({"out": args.out, "timing": report["timing"]}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
