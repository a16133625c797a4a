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

import dataclasses
import io
import json
import os
import pathlib
import tempfile
import zipfile

import numpy as np

from mns_drake.learning.inc_ksfa import (
    IncrementalKernelSFA, IncrementalLinearSFA, IncrementalPCA)
from mns_drake.learning.segmentation import (
    EpisodicSegmenter, SlowFeatureSegmenter)
from mns_drake.learning.fixed_hmm import FixedHMM
from mns_drake.learning.tgar_am import TGARAM
from mns_drake.learning.tgar_hmm import MotorClasses, TGARHMM
from mns_drake.learning.tgarm import TGARM

MODEL_SCHEMA = 1
_CLASSES = {cls.__name__: cls for cls in (
    IncrementalKernelSFA, IncrementalLinearSFA, IncrementalPCA,
    EpisodicSegmenter, SlowFeatureSegmenter, TGARM, TGARHMM, MotorClasses,
    TGARAM, FixedHMM)}


class ModelFileError(ValueError):
    """A model file that cannot be used."""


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
    if _CLASSES.get(name) is type(obj):
        transient = getattr(obj, "_transient", ())
        return {"__object__": name,
                "state": {k: _flatten(v, f"{key}/{k}", arrays)
                          for k, v in vars(obj).items()
                          if k not in transient}}
    raise TypeError(f"cannot save {key}: a {type(obj).__name__}")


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
        cls = _CLASSES[node["__object__"]]
        # A dataclass starts from its defaults: a file saved before a field
        # was added loads with that field's default.
        obj = cls() if dataclasses.is_dataclass(cls) else cls.__new__(cls)
        for k, v in node["state"].items():
            setattr(obj, k, _unflatten(v, arrays))
        return obj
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
    except (zipfile.BadZipFile, EOFError, OSError, KeyError, ValueError,
            TypeError, UnicodeDecodeError) as e:
        raise ModelFileError(f"model file '{path}' is truncated or corrupt "
                             f"({type(e).__name__}: {e})") from None
    return learned, metadata["scenario"]
