"""The block diagrams of the scenarios in ``diagrams/``, checked in beside
them: ``mns-drake diagrams`` writes ``NAME.PHASE.dot`` (and ``.svg`` where
Graphviz is installed) for each scenario file and phase; ``--check`` only
says which are out of date.

Drake numbers systems by a process-wide counter and lists edges in no
fixed order, so the DOT text is made canonical (``canonical_dot``).
"""

from __future__ import annotations

import pathlib
import re
import shutil
import subprocess

import numpy as np

from mns_drake.build import PHASES, BuildMnsDiagram
from mns_drake.persistence import write_atomically
from mns_drake.phase_types import untrained
from mns_drake.robot.actions import make_schedule
from mns_drake.scenario import load_scenario

FOLDER = pathlib.Path(__file__).resolve().parents[1] / "diagrams"
_ID = re.compile(r"(?<=\b_)\d+|(?<=\bs)\d+|(?<=\bcluster)\d+|"
                 r"(?<=\bclusters)\d+")


def canonical_dot(dot: str) -> str:
    """``dot`` with its system numbers renumbered 0, 1, ... in order of
    first appearance (the nodes come first, in a fixed order) and each run
    of edges sorted (Drake lists them in no fixed order)."""
    numbers = {}
    dot = _ID.sub(lambda m: str(numbers.setdefault(m.group(),
                                                   len(numbers))), dot)
    lines, edges = [], []
    for line in dot.splitlines(keepends=True):
        if " -> " in line:
            edges.append(line)
            continue
        lines += sorted(edges) + [line]
        edges = []
    return "".join(lines + sorted(edges))


def scenario_dot(path, phase: str) -> str:
    """The canonical DOT of scenario file ``path`` in ``phase`` (built
    with untrained areas: the structure does not depend on what is
    learned)."""
    scenario = load_scenario([path])
    schedule = make_schedule(labels=["RAR90"], repetitions=1,
                             duration_range_s=[1, 1], pause_range_s=[0, 0],
                             fluid_probability=0,
                             rng=np.random.default_rng(0))
    mns = BuildMnsDiagram(scenario=scenario, schedule=schedule, phase=phase,
                          learned=None if phase == "babbling"
                          else untrained(scenario))
    return canonical_dot(mns.diagram.GetGraphvizString(max_depth=1))


def render_diagrams(folder=FOLDER, *, check: bool = False) -> list:
    """Writes (or, with ``check``, compares) every scenario's diagrams;
    returns the DOT files that were (or would be) changed."""
    folder = pathlib.Path(folder)
    changed = []
    for path in sorted(folder.glob("*.yaml")):
        for phase in PHASES:
            dot = scenario_dot(path, phase)
            target = folder / f"{path.stem}.{phase}.dot"
            if target.is_file() and target.read_text() == dot:
                continue
            changed.append(target)
            if check:
                continue
            write_atomically(target, dot.encode())
            if shutil.which("dot"):
                svg = subprocess.run(["dot", "-Tsvg"], input=dot.encode(),
                                     capture_output=True, check=True).stdout
                write_atomically(target.with_suffix(".svg"), svg)
    return changed
