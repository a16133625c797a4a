"""The checks only built diagrams allow, made before anything is
simulated: every phase's diagram of a scenario built from untrained areas
(under a second for the default scenario), so that a plugin block that
breaks its contract or a ``log_signals`` pattern that matches no port
stops the run first."""

from __future__ import annotations

import dataclasses
import fnmatch

from mns_drake.diagram.build import PHASES, BuildMnsDiagram, area_ports
from mns_drake.pipeline.simulation import phase_schedule
from mns_drake.scenario import Scenario, ScenarioError


def preflight(scenario: Scenario) -> None:
    """Builds every phase's diagram of ``scenario`` with untrained areas
    (under a second for the default scenario) and checks what only built
    diagrams show, so that it fails before anything is simulated: each
    ``log_signals`` pattern whose SYSTEM names an area that is built (in
    some phase) must match one of its ports.
    Raises ``ScenarioError`` naming the pattern and the ports there are."""
    ports, learned = {}, None
    for phase in PHASES:
        mns = BuildMnsDiagram(scenario=scenario,
                              schedule=phase_schedule(scenario, phase),
                              phase=phase, learned=learned)
        ports.update(area_ports(a for a in [
            *mns.stsp.values(), mns.f5, mns.pf, mns.stsa, mns.aip,
            mns.behaviours]
            if a is not None))
        context = mns.diagram.CreateDefaultContext()
        if phase == "babbling":
            learned = mns.learned(context)
        elif phase == "association":
            learned = dataclasses.replace(mns.learned(context),
                                          stsp=learned.stsp)
    for i, pattern in enumerate(scenario.log_signals):
        # A pattern for an area this scenario switches off (stsa.* without
        # STSa) matches nothing and is no error; one for an area that is
        # built must match one of its ports.
        system = pattern.split(".")[0]
        of_system = sorted(name for name in ports if fnmatch.fnmatchcase(
            name.split(".")[0], system))
        if of_system and not any(fnmatch.fnmatchcase(name, pattern)
                                 for name in of_system):
            raise ScenarioError(
                f"scenario field 'log_signals[{i}]' = {pattern!r} matches "
                f"no port (there are: {', '.join(of_system)})")
