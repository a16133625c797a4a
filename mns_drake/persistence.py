"""model.npz: everything learned, saved atomically and loaded with checks.

The file is a NumPy ``.npz`` archive without pickles: every learned array
is an entry, and one ``metadata`` entry (JSON) holds the schema version,
the scenario it was learned under and the structure of the learned objects
(their class names, scalars, lists and references to the array entries).
Only the estimator classes of ``mns_drake.learning`` can be rebuilt, so
loading a file never runs code from it.

Writing goes to a temporary file in the same folder, is flushed to disk,
then renamed over the target: a writer killed midway leaves the previous
file as it was. Loading a missing, truncated, corrupt or wrong-version
file raises ``ModelFileError`` naming the file and the problem.
"""

from __future__ import annotations

import contextlib
import copy
import dataclasses
import hashlib
import io
import json
import os
import pathlib
import shutil
import tempfile
import uuid
import zipfile

import numpy as np

from mns_drake.learning.body_part_detector import BodyPartDetector
from mns_drake.learning.feature_stream import SlowFeatureSegmenter
from mns_drake.learning.fixed_hmm import FixedHMM
from mns_drake.learning.gaussians import GaussianNodes
from mns_drake.learning.inc_ksfa import (
    IncrementalKernelSFA,
    IncrementalLinearSFA,
    IncrementalPCA,
)
from mns_drake.learning.motor_classes import MotorClasses
from mns_drake.learning.segmentation import EpisodicSegmenter
from mns_drake.learning.tgar_am import TGARAM
from mns_drake.learning.tgar_hmm import TGARHMM
from mns_drake.learning.tgarm import TGARM

MODEL_SCHEMA = 1
_CLASSES = {cls.__name__: cls for cls in (
    IncrementalKernelSFA, IncrementalLinearSFA, IncrementalPCA,
    EpisodicSegmenter, SlowFeatureSegmenter, TGARM, TGARHMM, MotorClasses,
    TGARAM, FixedHMM, GaussianNodes, BodyPartDetector)}


class _UnknownClass(Exception):
    """An estimator class no module loaded defines (a plugin's)."""


def _known_classes() -> dict:
    """The classes a model file may hold: mns-drake's estimators and those
    of the plugin blocks registered (``mns_drake.plugins.registry``)."""
    from mns_drake.plugins.registry import model_classes
    return {**model_classes(), **_CLASSES}


class ModelFileError(ValueError):
    """A model file that cannot be used."""


class OutputError(ValueError):
    """An output folder or file that cannot be written."""


def _flatten(obj, key, arrays):
    if isinstance(obj, np.ndarray):
        arrays[key] = obj
        return {"__array__": key}
    if isinstance(obj, np.generic):
        return obj.item()
    if obj is None or isinstance(obj, (bool, int, float, str)):
        return obj
    if isinstance(obj, tuple):
        return {"__tuple__": [_flatten(v, f"{key}/{i}", arrays)
                              for i, v in enumerate(obj)]}
    if isinstance(obj, list):
        return [_flatten(v, f"{key}/{i}", arrays) for i, v in enumerate(obj)]
    if isinstance(obj, dict):
        return {"__dict__": [[_flatten(k, f"{key}/k{i}", arrays),
                              _flatten(v, f"{key}/v{i}", arrays)]
                             for i, (k, v) in enumerate(obj.items())]}
    name = type(obj).__name__
    # The shipped estimators first: plugins are looked up only for others.
    if (_CLASSES.get(name) or _known_classes().get(name)) is type(obj):
        transient = getattr(obj, "_transient", ())
        return {"__object__": name,
                "state": {k: _flatten(v, f"{key}/{k}", arrays)
                          for k, v in vars(obj).items()
                          if k not in transient}}
    raise TypeError(f"cannot save {key}: a {type(obj).__name__}")


# Fields a class gained after model files were first written, with the
# value an object from an older file takes: the one place loading fills
# new fields (add a line when a learned class gains an attribute).
ADDED_FIELDS = {
    "SlowFeatureSegmenter": {
        "tolerant_model": None, "tolerant_pending_": [],
        "tolerant_block_frames": None,
        "tolerant_features_": None, "framing_reference_": None,
        "framing_seen_": None, "framing_warp_": None,
        "change_half_width": 0, "recent_features_": [],
        "segmentation_components": 0, "tolerant_input": "image",
        "part_detector": None},
    # No noise floor: the paper's rule.
    "EpisodicSegmenter": {"noise_floor_factor": 0.0,
                          "noise_floor_frames": 90, "_recent": [],
                          "_levels": []},
    "MotorClasses": {"model": "tgar_hmm", "n_states": 10, "n_iter": 15,
                     "tol": 1e-2, "plugin": "", "plugin_settings": ""},
    # It ran every iteration: no tolerance.
    "FixedHMM": {"tol": float("-inf"), "log_likelihoods_": [],
                 "n_iter_": 0},
}


def _upgraded(name: str, state: dict) -> dict:
    """An older file's state of class ``name`` in today's fields."""
    if name == "FixedHMM" and "map_" in state:
        # FixedHMM kept its states in a TGARM it never grew (map_).
        old = state.pop("map_")
        nodes = GaussianNodes(old.means_.shape[1], old.Y_)
        nodes.set(old.means_, old.covariances_)
        state["states_"] = nodes
        for gone in ("pi0", "a0"):
            state.pop(gone, None)
    for field, value in ADDED_FIELDS.get(name, {}).items():
        state.setdefault(field, copy.deepcopy(value))
    return state


def _rebuild(cls, state: dict):
    if dataclasses.is_dataclass(cls):
        # A dataclass starts from its defaults.
        obj = cls()
    else:
        # The estimator's own constructor does not run: its learned state
        # is what the file holds.
        obj = cls.__new__(cls)
    for k, v in state.items():
        setattr(obj, k, v)
    return obj


def _unflatten(node, arrays):
    if isinstance(node, list):
        return [_unflatten(v, arrays) for v in node]
    if not isinstance(node, dict):
        return node
    if "__array__" in node:
        return arrays[node["__array__"]]
    if "__tuple__" in node:
        return tuple(_unflatten(v, arrays) for v in node["__tuple__"])
    if "__dict__" in node:
        return {_unflatten(k, arrays): _unflatten(v, arrays)
                for k, v in node["__dict__"]}
    if "__object__" in node:
        name = node["__object__"]
        state = {k: _unflatten(v, arrays) for k, v in node["state"].items()}
        cls = _CLASSES.get(name) or _known_classes().get(name)
        if cls is None:
            raise _UnknownClass(name)
        return _rebuild(cls, _upgraded(name, state))
    raise ValueError(f"unknown node {sorted(node)}")


def save_model(path, *, scenario_yaml: str, learned: dict) -> None:
    """Writes ``learned`` (name -> estimator, or nested lists and dicts of
    them) to ``path`` atomically."""
    path = pathlib.Path(path)
    arrays = {}
    structure = {name: _flatten(value, name, arrays)
                 for name, value in learned.items()}
    # Array entries are named a0, a1, ... (npz keys must be plain names).
    renames = {key: f"a{i}" for i, key in enumerate(arrays)}
    metadata = {"schema": MODEL_SCHEMA, "scenario": scenario_yaml,
                "learned": structure, "arrays": renames}
    buffer = io.BytesIO()
    np.savez(buffer, metadata=np.frombuffer(
        json.dumps(metadata).encode(), dtype=np.uint8),
        **{renames[k]: a for k, a in arrays.items()})
    write_atomically(path, buffer.getvalue())


def model_digest(path) -> str:
    """The SHA-256 of a model file's bytes, as a report records it: what
    ties a run's logs to the model that made them."""
    return hashlib.sha256(pathlib.Path(path).read_bytes()).hexdigest()


def write_atomically(path, data: bytes) -> None:
    """Writes ``data`` to ``path`` through a temporary file in the same
    folder, flushed to disk and renamed over it."""
    path = pathlib.Path(path)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.")
    try:
        # mkstemp makes the file private; give it the usual permissions.
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)
        with os.fdopen(fd, "wb") as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def check_out_dir(path, *, option: str = "--out", make: bool = True
                  ) -> pathlib.Path:
    """The output folder ``path``, proven writable so that a run fails
    before it simulates, not after: an existing folder by a file made and
    removed in it; one that does not exist yet by its nearest existing
    parent. With ``make``, the folder is made. Raises ``OutputError``
    naming ``option`` and the problem."""
    if not str(path).strip():
        raise OutputError(f"{option} is empty: name a folder")
    path = pathlib.Path(path)
    where = f"{option} '{path}'"
    if path.exists() and not path.is_dir():
        raise OutputError(f"{where} is a file, not a folder")
    parent = path
    while not parent.exists():
        parent = parent.parent
    if not parent.is_dir():
        raise OutputError(f"{where} cannot be made: '{parent}' is a file")
    try:
        with tempfile.TemporaryFile(dir=parent):
            pass
        if make:
            path.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise OutputError(f"{where} cannot be written: "
                          f"{e.strerror or e}") from None
    return path


def check_out_file(path, *, option: str = "--out") -> pathlib.Path:
    """An output file ``path``: not a folder, in a folder that exists (or
    can be made, and is) and can be written."""
    if not str(path).strip():
        raise OutputError(f"{option} is empty: name a file")
    path = pathlib.Path(path)
    if path.is_dir():
        raise OutputError(f"{option} '{path}' is a folder, not a file")
    check_out_dir(path.parent, option=f"{option} '{path}': its folder")
    return path


def load_model(path) -> tuple[dict, str]:
    """(learned, scenario YAML) from a file written by ``save_model``."""
    path = pathlib.Path(path)
    if not path.is_file():
        raise ModelFileError(f"model file '{path}' does not exist")
    try:
        with np.load(path, allow_pickle=False) as archive:
            metadata = json.loads(archive["metadata"].tobytes().decode())
            if not isinstance(metadata, dict) or "schema" not in metadata:
                raise ValueError("no schema version")
            if metadata["schema"] != MODEL_SCHEMA:
                raise ModelFileError(
                    f"model file '{path}' has schema version "
                    f"{metadata['schema']}; this mns-drake reads version "
                    f"{MODEL_SCHEMA}")
            arrays = {key: archive[name]
                      for key, name in metadata["arrays"].items()}
            learned = {name: _unflatten(node, arrays)
                       for name, node in metadata["learned"].items()}
    except ModelFileError:
        raise
    except _UnknownClass as e:
        raise ModelFileError(
            f"model file '{path}' holds a {e.args[0]}, which neither "
            "mns-drake nor a plugin loaded defines (--plugin MODULE loads "
            "the block that made it)") from None
    except (zipfile.BadZipFile, EOFError, OSError, KeyError, ValueError,
            TypeError, UnicodeDecodeError) as e:
        raise ModelFileError(f"model file '{path}' is truncated or corrupt "
                             f"({type(e).__name__}: {e})") from None
    return learned, metadata["scenario"]


@contextlib.contextmanager
def written_whole(folder):
    """A fresh hidden sibling of ``folder`` to write into, moved into
    ``folder``'s place when the block ends (what was there is replaced
    then, not before); removed if the block raises. A process killed
    midway leaves ``folder`` as it was and the sibling
    (``.NAME.partial-*``) beside it."""
    folder = pathlib.Path(folder)
    partial = folder.with_name(f".{folder.name}.partial-{uuid.uuid4().hex}")
    partial.mkdir(parents=True)
    try:
        yield partial
    except BaseException:
        shutil.rmtree(partial, ignore_errors=True)
        raise
    if folder.exists():
        shutil.rmtree(folder)
    partial.rename(folder)
