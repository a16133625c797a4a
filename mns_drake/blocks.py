"""Bring your own block: feature estimators for STSp from outside the
package, registered by name and chosen in a scenario.

A module registers a factory::

    from mns_drake import blocks

    @blocks.register_features("random_sfa", MyFeatures,
                              settings=MySettings)
    def make(settings, *, n_components, whiten_tol):
        return MyFeatures(...)

and a scenario selects it with ``stsp: {features: !Plugin {name:
random_sfa, settings: "{n_projections: 64}"}}`` (the settings are YAML
text read into the registered dataclass, fields and types checked like a
scenario's). ``mns-drake run --plugin my_module.py`` (or a module name)
imports the module first; an installed package registers its blocks
through the entry-point group ``mns_drake.blocks`` (each entry point a
module to import).

The contract of a feature block (``FeatureModel``) is what STSp's channel
uses (``learning/segmentation.py``): ``partial_fit(X)`` learns frames
(rows, in time order); ``expand(X)`` maps frames to the expanded vectors
z; after the first ``partial_fit``, ``mean_`` (the mean z) and ``W_`` (z's
size x the slow features, at most ``n_components`` of them) give the
features (z - mean_) W_; ``is_novel(x)`` says whether a frame must be
learned at once. ``check_feature_block`` holds a block to it before
anything is simulated. The estimator's class is registered with it, so
that ``model.npz`` can hold it (its attributes are saved as the shipped
estimators' are) and a later ``recall --plugin`` can load it.
"""

from __future__ import annotations

import dataclasses
import importlib
import importlib.metadata
import importlib.util
import pathlib
import sys
import typing

import numpy as np

ENTRY_POINT_GROUP = "mns_drake.blocks"


class BlockError(ValueError):
    """A plugin block that is unknown, cannot be loaded or breaks its
    contract."""


@typing.runtime_checkable
class FeatureModel(typing.Protocol):
    """STSp's feature block (see the module docstring)."""
    n_components: int

    def partial_fit(self, X): ...
    def expand(self, X) -> np.ndarray: ...
    def is_novel(self, x) -> bool: ...


@dataclasses.dataclass(frozen=True)
class FeatureBlock:
    name: str
    factory: typing.Callable
    model_class: type
    settings: type | None


_FEATURES: dict[str, FeatureBlock] = {}
_entry_points_loaded = False


def register_features(name: str, model_class: type, *,
                      settings: type | None = None):
    """Registers the decorated factory as STSp feature block ``name``; it
    returns a ``model_class``. ``settings``: a dataclass of the block's own
    settings (None: none)."""
    if not name.isidentifier():
        raise BlockError(f"feature block name {name!r} must be an "
                         "identifier")
    if settings is not None and not dataclasses.is_dataclass(settings):
        raise BlockError(f"feature block '{name}': settings must be a "
                         "dataclass")

    def register(factory):
        _FEATURES[name] = FeatureBlock(name, factory, model_class, settings)
        return factory
    return register


def model_classes() -> dict[str, type]:
    """Class name -> class of every registered block's estimator (what
    model.npz may hold besides the shipped estimators)."""
    return {b.model_class.__name__: b.model_class
            for b in feature_blocks().values()}


def feature_blocks() -> dict[str, FeatureBlock]:
    """The registered feature blocks, those of installed packages too."""
    global _entry_points_loaded
    if not _entry_points_loaded:
        _entry_points_loaded = True
        for entry in importlib.metadata.entry_points(
                group=ENTRY_POINT_GROUP):
            try:
                entry.load()
            except Exception as e:          # noqa: BLE001 - named
                raise BlockError(f"entry point '{entry.name}' of "
                                 f"{ENTRY_POINT_GROUP} cannot be loaded: "
                                 f"{type(e).__name__}: {e}") from None
    return dict(_FEATURES)


def load_plugins(modules) -> None:
    """Imports each plugin module: a path to a .py file or a module name
    (looked for from the current folder too)."""
    for module in modules or ():
        try:
            if module.endswith(".py"):
                path = pathlib.Path(module)
                if not path.is_file():
                    raise BlockError(f"--plugin '{module}' does not exist")
                name = f"mns_drake_plugin_{path.stem}"
                spec = importlib.util.spec_from_file_location(name, path)
                loaded = importlib.util.module_from_spec(spec)
                sys.modules[name] = loaded
                spec.loader.exec_module(loaded)
            else:
                if "" not in sys.path:
                    sys.path.insert(0, "")
                importlib.import_module(module)
        except BlockError:
            raise
        except Exception as e:              # noqa: BLE001 - named
            raise BlockError(f"--plugin '{module}' cannot be imported: "
                             f"{type(e).__name__}: {e}") from None


def make_feature_block(name: str, settings_yaml: str, *, n_components: int,
                       whiten_tol: float, field: str = "stsp.features"):
    """A new estimator of registered feature block ``name``."""
    from mns_drake.scenario.errors import ScenarioError
    from mns_drake.scenario.loading import load_typed

    known = feature_blocks()
    if name not in known:
        raise ScenarioError(
            f"scenario field '{field}.name' = {name!r}: no feature block of "
            "that name is registered (known: "
            f"{', '.join(sorted(known)) or 'none'}; --plugin MODULE "
            "registers one)")
    block = known[name]
    settings = None
    if block.settings is not None:
        settings = load_typed(block.settings, settings_yaml,
                              f"scenario field '{field}.settings'",
                              kind=f"feature block '{name}'")
    elif settings_yaml.strip():
        raise ScenarioError(f"scenario field '{field}.settings': feature "
                            f"block '{name}' takes no settings")
    model = block.factory(settings, n_components=n_components,
                          whiten_tol=whiten_tol)
    if not isinstance(model, block.model_class):
        raise BlockError(f"feature block '{name}' made a "
                         f"{type(model).__name__}, not the "
                         f"{block.model_class.__name__} it registered")
    return model


def check_feature_block(name: str, model, n_inputs: int) -> None:
    """Holds a feature block's estimator to the contract on a few random
    frames of STSp's input size; raises ``BlockError`` naming the block and
    what is wrong."""
    where = f"feature block '{name}' ({type(model).__name__})"
    missing = [m for m in ("partial_fit", "expand", "is_novel")
               if not callable(getattr(model, m, None))]
    if not isinstance(getattr(model, "n_components", None), int):
        missing.append("n_components (an int)")
    if missing:
        raise BlockError(f"{where} lacks {', '.join(missing)}")
    X = np.random.default_rng(0).uniform(size=(12, n_inputs))
    try:
        model.partial_fit(X)
        Z = np.asarray(model.expand(X))
        mean, W = np.asarray(model.mean_), np.asarray(model.W_)
        novel = model.is_novel(X[0])
    except AttributeError as e:
        raise BlockError(f"{where}: {e}") from None
    except Exception as e:                  # noqa: BLE001 - named
        raise BlockError(f"{where} fails on {n_inputs}-value frames: "
                         f"{type(e).__name__}: {e}") from None
    if Z.ndim != 2 or Z.shape[0] != len(X):
        raise BlockError(f"{where}: expand of {len(X)} frames gave shape "
                         f"{Z.shape}, not ({len(X)}, size of z)")
    if mean.shape != (Z.shape[1],) or W.ndim != 2 or \
            W.shape[0] != Z.shape[1] or W.shape[1] > model.n_components:
        raise BlockError(
            f"{where}: mean_ {mean.shape} and W_ {W.shape} do not fit z of "
            f"size {Z.shape[1]} and n_components {model.n_components}")
    if not isinstance(novel, (bool, np.bool_)):
        raise BlockError(f"{where}: is_novel gave {novel!r}, not a bool")
