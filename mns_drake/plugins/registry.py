"""Bring your own block: estimators and whole areas from outside the
package, registered by name and chosen in a scenario.

Three estimators and the five areas can be swapped (docs/design.md,
"Blocks and their contracts", lists every contract):

==============  ==========================  ================================
kind            registered with             chosen in a scenario by
==============  ==========================  ================================
features        ``register_features``       ``stsp: {features: !Plugin ..}``
motor_model     ``register_motor_model``    ``f5: {model: !Plugin ..}``
memory          ``register_memory``         ``pf`` / ``stsa: {memory: ..}``
stsp, f5, pf,   ``register_area(AREA, ..)`` ``area_blocks: {AREA: {name:
stsa, aip,                                  .., settings: ..}}``
behaviours
==============  ==========================  ================================

A module registers a factory::

    from mns_drake import plugins

    @plugins.register_features("random_sfa", MyFeatures,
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

Each kind has a contract: a ``typing.Protocol`` here for the estimators
(``FeatureModel``, ``MotorModel``, ``Memory``), the ports, update and
accessors of ``areas/contracts.py`` for the areas. A block is held to its
contract when a diagram is built (``mns-drake run`` builds every phase's
diagram before it simulates), and refused with one ``BlockError`` naming
the block and what is missing. The estimator's class is registered with
it, so that ``model.npz`` can hold it (its attributes are saved as the
shipped estimators' are) and a later ``recall --plugin`` can load it.
"""

from __future__ import annotations

import dataclasses
import functools
import importlib
import importlib.metadata
import importlib.util
import pathlib
import sys
import typing

import numpy as np

from mns_drake.scenario.areas import AREAS

ENTRY_POINT_GROUP = "mns_drake.blocks"


# Kind -> how errors name a block of that kind.
KINDS = {"features": "feature block", "motor_model": "motor model",
         "memory": "memory block",
         **{area: f"{area} area block" for area in AREAS}}


class BlockError(ValueError):
    """A plugin block that is unknown, cannot be loaded or breaks its
    contract."""


@typing.runtime_checkable
class FeatureModel(typing.Protocol):
    """STSp's feature block: what its channel uses
    (``learning/segmentation.py``). ``partial_fit(X)`` learns frames (rows,
    in time order); ``expand(X)`` maps frames to the expanded vectors z;
    after the first ``partial_fit``, ``mean_`` (the mean z) and ``W_`` (z's
    size x the slow features, at most ``n_components`` of them) give the
    features (z - mean_) W_; ``is_novel(x)`` says whether a frame must be
    learned at once."""
    n_components: int

    def partial_fit(self, X): ...
    def expand(self, X) -> np.ndarray: ...
    def is_novel(self, x) -> bool: ...


@typing.runtime_checkable
class MotorModel(typing.Protocol):
    """The model of one of F5's motor classes (``MotorClasses`` makes one
    per class): what F5 classifies with, plays back and shows.

    ``partial_fit(O)`` learns one segment (frames x arm joints);
    ``resonance(O, partial=False)`` is how well a segment (or, with
    ``partial``, its beginning) fits the class, in [0, 1] (Eq 15; a
    segment joins the class of highest resonance); ``generate(n)`` plays
    the class back as n frames. After a fit: ``gaussians``, the states'
    ``GaussianNodes`` (``means_``, ``cholesky_inv()``, ``half_logdet()``:
    F5's active node, Eq 14), ``n_states_``, ``n_samples_seen_``,
    ``n_sequences_`` and ``distance_sum_`` (the frames' summed distance to
    their states: the generalization error of Fig 13). Subclassing
    ``learning.hmm.LeftToRightHMM`` gives all but ``partial_fit``."""
    def partial_fit(self, O): ...
    def resonance(self, O, *, partial: bool = False) -> float: ...
    def generate(self, n_frames: int) -> np.ndarray: ...


@typing.runtime_checkable
class Memory(typing.Protocol):
    """PF's and STSa's associative memory (``learning/tgar_am.py``): what
    ``areas/visual_memory.py`` uses. ``memorize(V, label)`` learns a
    sequence (rows) under a label, ``rememorize(label, sequences)``
    replaces a label's by those sequences, ``associate(key, response)``
    strengthens an edge; ``recall_auto(V, labels=None, partial=False,
    end_vigilance=None, path_vigilance=None)`` gives (label, resonance) of
    the label recalling V among ``labels`` (its end frames and its whole
    path tested at those vigilances when given; ``end_vigilance`` may
    be a pair, one end's and the other's), or (None, best
    resonance); ``recall_hetero(key)`` the response most
    associated with a key (None if none). ``memory_`` maps each label
    learned to its sub-network. Optional: ``sharing_copy(label)``, a copy
    to learn ``label`` in that shares what learning it leaves alone
    (without it, the area copies the whole memory before it learns)."""
    memory_: dict

    def memorize(self, V, label) -> None: ...
    def rememorize(self, label, sequences) -> None: ...
    def associate(self, key, response) -> None: ...
    def recall_auto(self, V, *, labels=None, partial: bool = False,
                    end_vigilance: float | tuple[float, float] | None = None,
                    path_vigilance: float | None = None): ...
    def recall_hetero(self, key): ...


@dataclasses.dataclass(frozen=True)
class Block:
    kind: str
    name: str
    factory: typing.Callable
    model_class: type
    settings: type | None


_BLOCKS: dict[tuple[str, str], Block] = {}
_entry_points_loaded = False


def register(kind: str, name: str, model_class: type, *,
             settings: type | None = None):
    """Registers the decorated factory as block ``name`` of ``kind`` (one
    of ``KINDS``); it returns a ``model_class``. ``settings``: a dataclass
    of the block's own settings (None: none)."""
    if kind not in KINDS:
        raise BlockError(f"block kind {kind!r} is not one of "
                         f"{', '.join(KINDS)}")
    what = KINDS[kind]
    if not name.isidentifier():
        raise BlockError(f"{what} name {name!r} must be an identifier")
    if not isinstance(model_class, type):
        raise BlockError(f"{what} '{name}': model_class must be a class")
    if settings is not None and not dataclasses.is_dataclass(settings):
        raise BlockError(f"{what} '{name}': settings must be a dataclass")

    def decorate(factory):
        _BLOCKS[kind, name] = Block(kind, name, factory, model_class,
                                    settings)
        return factory
    return decorate


# factory(settings, *, n_components, whiten_tol) -> a FeatureModel.
register_features = functools.partial(register, "features")
# factory(settings, *, vigilance, initial_covariance, covariance_floor)
# -> a new MotorModel (one per class).
register_motor_model = functools.partial(register, "motor_model")
# factory(settings, *, vigilance, initial_covariance, covariance_floor,
# recall_match) -> a Memory.
register_memory = functools.partial(register, "memory")


def register_area(area: str, name: str, system_class: type, *,
                  settings: type | None = None):
    """Registers the decorated factory as a whole ``area`` (one of
    ``AREAS``): ``factory(settings, **kwargs)`` gets the keyword arguments
    the shipped area's constructor gets and returns a ``system_class``
    (a LeafSystem meeting ``areas/contracts.py``)."""
    if area not in AREAS:
        raise BlockError(f"area {area!r} is not one of {', '.join(AREAS)}")
    return register(area, name, system_class, settings=settings)


def blocks_of(kind: str) -> dict[str, Block]:
    """The registered blocks of ``kind``, those of installed packages
    too."""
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
    return {name: b for (k, name), b in _BLOCKS.items() if k == kind}


def model_classes() -> dict[str, type]:
    """Class name -> class of every registered estimator (what model.npz
    may hold besides the shipped estimators)."""
    return {b.model_class.__name__: b.model_class
            for kind in ("features", "motor_model", "memory")
            for b in blocks_of(kind).values()}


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


def make_block(kind: str, name: str, settings_yaml: str, *, field: str,
               **kwargs):
    """A new block ``name`` of ``kind`` from its registered factory, given
    ``kwargs``; ``field`` is the scenario field that chose it."""
    from mns_drake.scenario.errors import ScenarioError
    from mns_drake.scenario.loading import load_typed

    what, known = KINDS[kind], blocks_of(kind)
    if name not in known:
        raise ScenarioError(
            f"scenario field '{field}.name' = {name!r}: no {what} of that "
            f"name is registered (known: {', '.join(sorted(known)) or 'none'}"
            "; --plugin MODULE registers one)")
    block = known[name]
    settings = None
    if block.settings is not None:
        settings = load_typed(block.settings, settings_yaml,
                              f"scenario field '{field}.settings'",
                              kind=f"{what} '{name}'")
    elif settings_yaml.strip():
        raise ScenarioError(f"scenario field '{field}.settings': {what} "
                            f"'{name}' takes no settings")
    try:
        made = block.factory(settings, **kwargs)
    except Exception as e:                  # noqa: BLE001 - named
        raise BlockError(f"{what} '{name}' cannot be made: "
                         f"{type(e).__name__}: {e}") from None
    if not isinstance(made, block.model_class):
        raise BlockError(f"{what} '{name}' made a {type(made).__name__}, "
                         f"not the {block.model_class.__name__} it "
                         "registered")
    return made


def make_feature_block(name: str, settings_yaml: str, *, n_components: int,
                       whiten_tol: float, field: str = "stsp.features"):
    """A new estimator of registered feature block ``name``."""
    return make_block("features", name, settings_yaml, field=field,
                      n_components=n_components, whiten_tol=whiten_tol)


def _where(kind, name, model) -> str:
    return f"{KINDS[kind]} '{name}' ({type(model).__name__})"


def _lacking(kind, name, model, methods, attributes=()) -> None:
    missing = [m for m in methods if not callable(getattr(model, m, None))]
    missing += [a for a in attributes if not hasattr(model, a)]
    if missing:
        raise BlockError(f"{_where(kind, name, model)} lacks "
                         f"{', '.join(missing)}")


def _trying(kind, name, model, what, call):
    try:
        return call()
    except BlockError:
        raise
    except AttributeError as e:
        raise BlockError(f"{_where(kind, name, model)}: {e}") from None
    except Exception as e:                  # noqa: BLE001 - named
        raise BlockError(f"{_where(kind, name, model)} fails on {what}: "
                         f"{type(e).__name__}: {e}") from None


def check_feature_block(name: str, model, n_inputs: int) -> None:
    """Holds a feature block's estimator to ``FeatureModel`` on a few
    random frames of STSp's input size; raises ``BlockError`` naming the
    block and what is wrong."""
    where = _where("features", name, model)
    _lacking("features", name, model, ("partial_fit", "expand", "is_novel"))
    if not isinstance(getattr(model, "n_components", None), int):
        raise BlockError(f"{where} lacks n_components (an int)")
    X = np.random.default_rng(0).uniform(size=(12, n_inputs))

    def run():
        model.partial_fit(X)
        return (np.asarray(model.expand(X)), np.asarray(model.mean_),
                np.asarray(model.W_), model.is_novel(X[0]))
    Z, mean, W, novel = _trying("features", name, model,
                                f"{n_inputs}-value frames", run)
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


def _segments(dim: int, n: int = 2, frames: int = 20) -> list:
    """Smooth random segments (a sweep between two random poses each)."""
    rng = np.random.default_rng(0)
    s = np.linspace(0.0, 1.0, frames)[:, None]
    out = []
    for _ in range(n):
        a, b = rng.uniform(-1, 1, (2, dim))
        out.append(a + s * (b - a) + rng.normal(0, 0.01, (frames, dim)))
    return out


def check_motor_model(name: str, model, dim: int) -> None:
    """Holds a motor model to ``MotorModel`` on two random segments of
    ``dim`` arm joints."""
    kind, where = "motor_model", _where("motor_model", name, model)
    _lacking(kind, name, model, ("partial_fit", "resonance", "generate"))
    O1, O2 = _segments(dim)

    def run():
        model.partial_fit(O1)
        model.partial_fit(O2)
        scores = (model.resonance(O1), model.resonance(O1[:5],
                                                       partial=True))
        g = model.gaussians
        return (scores, np.asarray(model.generate(7)), g,
                np.asarray(g.means_), np.asarray(g.cholesky_inv()),
                np.asarray(g.half_logdet()))
    scores, played, g, means, chol_inv, half_logdet = _trying(
        kind, name, model, f"segments of {dim} joints", run)
    _lacking(kind, name, model, (), ("n_states_", "n_samples_seen_",
                                     "n_sequences_", "distance_sum_"))
    for s in scores:
        if not isinstance(s, (float, np.floating)) or not 0 <= s <= 1:
            raise BlockError(f"{where}: resonance gave {s!r}, not a number "
                             "in [0, 1]")
    if played.shape != (7, dim):
        raise BlockError(f"{where}: generate(7) gave shape {played.shape}, "
                         f"not (7, {dim})")
    n = model.n_states_
    if means.shape != (n, dim) or chol_inv.shape != (n, dim, dim) or \
            half_logdet.shape != (n,):
        raise BlockError(
            f"{where}: gaussians (means_ {means.shape}, cholesky_inv() "
            f"{chol_inv.shape}, half_logdet() {half_logdet.shape}) do not "
            f"fit n_states_ {n} of {dim} joints")


def check_memory(name: str, memory, n_features: int) -> None:
    """Holds a memory block to ``Memory`` on random sequences of
    ``n_features`` slow features."""
    kind, where = "memory", _where("memory", name, memory)
    _lacking(kind, name, memory, ("memorize", "rememorize", "associate",
                                  "recall_auto", "recall_hetero"))
    V1, V2 = (10 * V for V in _segments(n_features))

    def run():
        memory.memorize(V1, "v0:0")
        memory.memorize(V2, "v0:1")
        memory.rememorize("v0:1", [V2, V2])
        memory.associate("v0:0", 0)
        labels = ["v0:0", "v0:1"]
        memory.recall_auto(V1, labels=labels, end_vigilance=0.9,
                           path_vigilance=0.5)
        memory.recall_auto(V1, labels=labels, end_vigilance=(0.9, 0.8))
        return (memory.recall_auto(V1, labels=labels),
                memory.recall_auto(V1[:5], labels=labels, partial=True),
                memory.recall_hetero("v0:0"), memory.recall_hetero("v9:9"),
                memory.memory_)
    recalled, early, hetero, unknown, learned = _trying(
        kind, name, memory, f"sequences of {n_features} features", run)
    for r in (recalled, early):
        if not (isinstance(r, tuple) and len(r) == 2 and
                (r[0] is None or r[0] in ("v0:0", "v0:1"))):
            raise BlockError(f"{where}: recall_auto gave {r!r}, not (a "
                             "label given or None, resonance)")
    if hetero != 0 or unknown is not None:
        raise BlockError(f"{where}: recall_hetero gave {hetero!r} for a key "
                         f"associated with 0 and {unknown!r} for one never "
                         "seen (None)")
    if not isinstance(learned, dict) or set(learned) != {"v0:0", "v0:1"}:
        raise BlockError(f"{where}: memory_ must map each label learned to "
                         f"its sub-network, not {learned!r}")


def plugin_paths(plugins) -> list[str]:
    """``--plugin`` modules as a worker finds them: .py files absolute."""
    return [str(pathlib.Path(m).resolve()) if m.endswith(".py") else m
            for m in plugins or ()]
