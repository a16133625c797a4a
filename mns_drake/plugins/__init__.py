"""Blocks a scenario file names in place of the paper's areas: the
registry (``registry.py``), what a plug-in module imports::

    from mns_drake import plugins

    @plugins.register_features("random_sfa", MyFeatures, settings=...)
    def make(settings, *, n_components, whiten_tol): ...
"""

from mns_drake.plugins.registry import (
    BlockError,
    FeatureModel,
    Memory,
    MotorModel,
    load_plugins,
    register,
    register_area,
    register_features,
    register_memory,
    register_motor_model,
)

__all__ = ["BlockError", "FeatureModel", "Memory", "MotorModel",
           "load_plugins", "register", "register_area", "register_features",
           "register_memory", "register_motor_model"]
