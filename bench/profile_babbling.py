"""cProfile of a stretch of the default scenario's babbling phase.

    python bench/profile_babbling.py [SECONDS] [FROM] [--top N] [--sinks]

Simulates the babbling diagram up to FROM simulated seconds (default 95:
the kernel dictionaries are full by then, the steady state), then profiles
the next SECONDS (default 15) and prints the top costs by own time and
real time over the stretch. With --sinks, the same of the diagram whose
areas are sinks (the brain-overhead benchmark's denominator).
"""

from __future__ import annotations

import argparse
import cProfile
import pathlib
import pstats
import sys
import time

from mns_drake.diagram.build import BuildMnsDiagram
from mns_drake.pipeline import simulation
from mns_drake.scenario import load_scenario

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))

from run_benchmarks import sinks_simulator  # noqa: E402


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("seconds", nargs="?", type=float, default=15.0)
    parser.add_argument("start", nargs="?", type=float, default=95.0)
    parser.add_argument("--top", type=int, default=25)
    parser.add_argument("--sinks", action="store_true",
                        help="profile the diagram of sinks instead")
    args = parser.parse_args()
    scenario = load_scenario([])
    schedule = simulation.phase_schedule(scenario, "babbling")
    if args.sinks:
        simulator = sinks_simulator(scenario, schedule)
    else:
        simulator = simulation.make_simulator(BuildMnsDiagram(
            scenario=scenario, schedule=schedule))
    with simulation.single_threaded_blas():
        simulator.Initialize()
        simulator.AdvanceTo(args.start)
        profile = cProfile.Profile()
        t0 = time.perf_counter()
        profile.enable()
        simulator.AdvanceTo(args.start + args.seconds)
        profile.disable()
        wall = time.perf_counter() - t0
    print(f"{args.seconds} s simulated in {wall:.1f} s wall (profiled): "
          f"real time {args.seconds / wall:.2f}")
    pstats.Stats(profile).sort_stats("tottime").print_stats(args.top)


if __name__ == "__main__":
    main()
