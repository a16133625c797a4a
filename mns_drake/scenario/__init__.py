"""The scenario: everything a run of mns-drake is configured by.

- ``schema``: the dataclasses (``Scenario``, the scene and schedules)
  and defaults; ``areas``: the brain areas' blocks and their variants;
- ``loading``: YAML files and ``--set`` laid over each other, every field
  name and type checked before Drake's ``yaml_load_typed`` reads them;
- ``validation``: every value against its allowed range.

Bad input raises ``ScenarioError`` naming the file or ``--set``, the field,
what was given and what is allowed; the command line turns it into one
line and exit status 2.
"""

from mns_drake.scenario.areas import (
    F5Config,
    FixedHmm,
    IncKsfa,
    LinearSfa,
    Pca,
    PFConfig,
    Plugin,
    STSaConfig,
    STSpConfig,
    TgarAm,
    TgarHmm,
)
from mns_drake.scenario.errors import ScenarioError
from mns_drake.scenario.loading import load_scenario
from mns_drake.scenario.schema import (
    Babbling,
    GroundTruth,
    ImageRotation,
    Perspective,
    Recall,
    Robot,
    Scenario,
    ViewpointVariety,
)
from mns_drake.scenario.validation import validate

__all__ = ["F5Config", "PFConfig", "STSaConfig", "STSpConfig",
           "Babbling", "FixedHmm",
           "GroundTruth", "ImageRotation", "IncKsfa", "LinearSfa", "Pca",
           "Perspective", "Plugin", "Recall", "Robot", "Scenario",
           "ScenarioError", "TgarAm", "TgarHmm", "ViewpointVariety",
           "load_scenario", "validate"]
