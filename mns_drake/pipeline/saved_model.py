"""A saved model (``model.npz``): what a run writes, what ``recall``,
``views`` and ``replay`` read back, and what a scenario laid over it may
change (a saved model recalls as it learned: ``check_fits``)."""

from __future__ import annotations

import dataclasses

from pydrake.common.yaml import yaml_dump_typed

from mns_drake.diagram.phase_types import Learned
from mns_drake.learning.tgar_am import TGARAM
from mns_drake.persistence import ModelFileError, load_model, save_model
from mns_drake.scenario import Scenario, ScenarioError

# What PF's and STSa's memories learned with: a saved model fixes them.
_LEARNED_WITH = ("vigilance", "initial_covariance", "covariance_floor",
                 "vigilance_features")


def check_fits(scenario: Scenario, learned: Learned) -> None:
    """Refuses a scenario that says otherwise than a saved model of what
    the model fixed: the number of slow features its STSp channels
    learned (own and view-tolerant) and segment on, what the view-tolerant
    ones read, and the settings
    PF's and STSa's memories learned with (their recall_match may
    change). Raises ``ScenarioError`` naming the first field."""
    def refuse(field, value, learned_value, what):
        raise ScenarioError(
            f"{field}: {value!r} is not the model's {learned_value!r} "
            f"({what}); a saved model recalls as it learned (learn again "
            "with 'mns-drake run' to change it)")

    n, tolerant = scenario.stsp.n_components, \
        scenario.viewpoint_variety.components(scenario.stsp)
    segmenting = scenario.stsp.segmentation_components or n
    for view, channel in learned.stsp.items():
        if channel.model.n_components != n:
            refuse("stsp.n_components", n, channel.model.n_components,
                   f"the slow features STSp {view} learned")
        learned_segmenting = channel.segmentation_components or n
        if learned_segmenting != segmenting:
            refuse("stsp.segmentation_components",
                   scenario.stsp.segmentation_components,
                   channel.segmentation_components,
                   f"the slow features STSp {view} segments on")
        t = channel.tolerant_model
        if t is not None and t.n_components != tolerant:
            refuse("viewpoint_variety.n_components",
                   scenario.viewpoint_variety.n_components, t.n_components,
                   f"the view-tolerant features STSp {view} learned")
        reads = scenario.viewpoint_variety.tolerant_input
        if t is not None and channel.tolerant_input != reads:
            refuse("viewpoint_variety.tolerant_input", reads,
                   channel.tolerant_input,
                   f"what STSp {view}'s view-tolerant features read")
    for area in ("pf", "stsa"):
        memory, config = getattr(learned, area), getattr(scenario, area)
        if not isinstance(memory, TGARAM):
            continue
        for field in _LEARNED_WITH:
            if getattr(memory, field) != getattr(config, field):
                refuse(f"{area}.{field}", getattr(config, field),
                       getattr(memory, field),
                       f"what {area.upper()}'s visual classes learned with")


def recall_scenario(scenario: Scenario, learned: Learned) -> Scenario:
    """``scenario`` as a saved model can recall it (``check_fits`` first):
    a perspective it has no STSp for is one never trained; without STSa
    (an ablation), recall is without it too."""
    check_fits(scenario, learned)
    scenario = dataclasses.replace(scenario, perspectives=[
        dataclasses.replace(p, trained=p.trained and p.name in learned.stsp)
        for p in scenario.perspectives])
    if learned.stsa is None:
        scenario = dataclasses.replace(scenario, stsa=dataclasses.replace(
            scenario.stsa, enabled=False))
    return scenario


def save_learned(out_dir, scenario, learned: Learned, class_names,
                 f5_segments):
    save_model(out_dir / "model.npz", scenario_yaml=yaml_dump_typed(scenario),
               learned={"stsp": learned.stsp, "f5": learned.f5,
                        "f5_segments": f5_segments,
                        "f5_class_names": {int(c): n for c, n in
                                           class_names.items()},
                        "pf": learned.pf, "stsa": learned.stsa,
                        "stsa_units": learned.stsa_units,
                        "aip": learned.aip})


def load_learned(path) -> tuple[Learned, dict, str]:
    """(learned, motor class names, scenario YAML) of a model file."""
    data, scenario_yaml = load_model(path)
    missing = {"stsp", "f5", "pf", "f5_class_names"} - {
        k for k, v in data.items() if v is not None}
    if missing:
        raise ModelFileError(f"model file '{path}' lacks "
                             f"{', '.join(sorted(missing))}: it was not "
                             "written by a full run")
    learned = Learned(stsp=data["stsp"], f5=data["f5"], pf=data["pf"],
                      stsa=data.get("stsa"),
                      stsa_units=data.get("stsa_units") or {},
                      aip=data.get("aip"))
    return learned, data["f5_class_names"], scenario_yaml
