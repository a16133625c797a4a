"""The block diagrams of the scenario files in ``scenarios/``, checked in
under ``diagrams/``: ``mns-drake diagrams`` writes ``NAME.PHASE.dot``
(and ``.svg`` where Graphviz is installed) for each scenario file and
phase (the scene, the motor commands, the brain and the logging, each
one block), and ``NAME.scene.dot`` and ``NAME.brain.dot``, the recall's
scene and brain sub-diagrams; ``--check`` only says which are out of
date.

Drake numbers systems by a process-wide counter and lists edges in no
fixed order, so the DOT text is made canonical (``canonical_dot``).
"""

from __future__ import annotations

import pathlib
import re
import shutil
import subprocess

import numpy as np
from pydrake.systems.framework import Diagram

from mns_drake.diagram.build import PHASES, BuildMnsDiagram
from mns_drake.diagram.phase_types import untrained
from mns_drake.persistence import write_atomically
from mns_drake.robot.actions import make_schedule
from mns_drake.scenario import load_scenario

ROOT = pathlib.Path(__file__).resolve().parents[2]
SCENARIOS, PICTURES = ROOT / "scenarios", ROOT / "diagrams"
_ID = re.compile(r"(?<=\b_)\d+|(?<=\bs)\d+|(?<=\bcluster)\d+|"
                 r"(?<=\bclusters)\d+")


def wires(diagram) -> dict:
    """(system name, input port name) -> (system name, output port name)
    of every leaf system's input in ``diagram``, followed through nested
    diagrams' exported ports (the brain sub-diagram's, say) to the leaf
    systems at both ends."""
    found = {}
    for (sink, i), (source, j) in diagram.connection_map().items():
        while isinstance(source, Diagram):
            source, j = source.get_output_port_locator(j)
        for leaf, k in _input_leaves(sink, i):
            found[leaf.get_name(), leaf.get_input_port(k).get_name()] = (
                source.get_name(), source.get_output_port(j).get_name())
    for system in diagram.GetSystems():
        if isinstance(system, Diagram):
            found.update(wires(system))
    return found


def _input_leaves(system, i) -> list:
    if not isinstance(system, Diagram):
        return [(system, i)]
    return [leaf for inner, k in system.GetInputPortLocators(i)
            for leaf in _input_leaves(inner, k)]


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


def scenario_dots(path) -> dict:
    """File name -> canonical DOT of scenario file ``path``: each phase's
    whole diagram (``NAME.PHASE.dot``, its sub-diagrams a block each), the
    recall's scene, where every camera is (``NAME.scene.dot``), and its
    brain, where every pathway is (``NAME.brain.dot``). Built with
    untrained areas: the structure does not depend on what is learned."""
    scenario = load_scenario([path])
    schedule = make_schedule(labels=["RAR90"], repetitions=1,
                             duration_range_s=[1, 1], pause_range_s=[0, 0],
                             fluid_probability=0,
                             rng=np.random.default_rng(0))
    stem = pathlib.Path(path).stem
    dots = {}
    for phase in PHASES:
        mns = BuildMnsDiagram(scenario=scenario, schedule=schedule,
                              phase=phase, learned=None if phase == "babbling"
                              else untrained(scenario))
        dots[f"{stem}.{phase}.dot"] = canonical_dot(
            mns.diagram.GetGraphvizString(max_depth=1))
        if phase == "recall":
            for part, diagram in sub_diagrams(mns).items():
                dots[f"{stem}.{part}.dot"] = canonical_dot(
                    diagram.GetGraphvizString(max_depth=1))
    return dots


def render_diagrams(scenarios=SCENARIOS, pictures=PICTURES, *,
                    check: bool = False) -> list:
    """Writes into ``pictures`` (or, with ``check``, compares) the
    diagrams of every scenario file in ``scenarios``; returns the DOT files
    that were (or would be) changed."""
    changed = []
    for path in sorted(pathlib.Path(scenarios).glob("*.yaml")):
        for name, dot in scenario_dots(path).items():
            target = pathlib.Path(pictures) / name
            if target.is_file() and target.read_text() == dot:
                continue
            changed.append(target)
            if not check:
                write_drawing(target, dot)
    return changed


def write_drawing(target, dot: str) -> None:
    """Writes ``dot`` to ``target`` (NAME.dot) and, where Graphviz is
    installed, its picture beside it (NAME.svg)."""
    target = pathlib.Path(target)
    write_atomically(target, dot.encode())
    if shutil.which("dot"):
        svg = subprocess.run(["dot", "-Tsvg"], input=dot.encode(),
                             capture_output=True, check=True).stdout
        write_atomically(target.with_suffix(".svg"), svg)


def sub_diagrams(mns) -> dict:
    """Part name -> each sub-diagram of ``mns`` drawn on its own: the
    scene and the brain (an association replay has no scene)."""
    parts = {"scene": None if mns.scene is None else mns.scene.diagram,
             "brain": mns.brain}
    return {name: d for name, d in parts.items() if d is not None}
