"""Loading scenario files: each laid over the ones before, then ``--set``.

Before Drake's ``yaml_load_typed`` reads a source, every key is checked
against the schema (an unknown one is named with the nearest valid one)
and every plain value against its field's type, so that a wrong type names
its field and the type wanted instead of surfacing as a conversion error.
"""


import dataclasses
import difflib
import pathlib
import typing

import yaml
from pydrake.common.yaml import yaml_load_typed

from mns_drake.scenario.errors import ScenarioError
from mns_drake.scenario.schema import Scenario
from mns_drake.scenario.validation import validate

# What a plain field's value must be, as the error says it.
_WANTED = {bool: "true or false", int: "an integer", float: "a number",
           str: "a string"}


def schema_fields(schema) -> dict[str, typing.Any] | None:
    if dataclasses.is_dataclass(schema):
        hints = typing.get_type_hints(schema)
        return {f.name: hints[f.name] for f in dataclasses.fields(schema)}
    fields = getattr(schema, "__fields__", None)
    if fields is not None:
        return {f.name: f.type for f in fields}
    return None


def _is_number(value) -> bool:
    if isinstance(value, str):
        # PyYAML reads 1e-3 (no dot) as a string; Drake reads it as a float.
        try:
            float(value)
        except ValueError:
            return False
        return True
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def _type_ok(value, schema) -> bool:
    if schema is bool:
        return isinstance(value, bool)
    if schema is int:
        return isinstance(value, int) and not isinstance(value, bool)
    if schema is float:
        return _is_number(value)
    return isinstance(value, str)


def check_fields(data, schema, where: str, path: str = "", *,
                 kind: str = "scenario") -> None:
    """Raises ``ScenarioError`` for the first unknown key or wrongly typed
    value of ``data`` (YAML) against ``schema``."""
    def fail(wanted):
        raise ScenarioError(f"{where}: {kind} field '{path}' = {data!r} "
                            f"must be {wanted}")

    fields = schema_fields(schema)
    if fields is not None:
        if not isinstance(data, dict):
            fail("a mapping of field names to values")
        for key, value in data.items():
            name = f"{path}.{key}" if path else str(key)
            if key not in fields:
                near = difflib.get_close_matches(str(key), fields, n=1)
                hint = f"; did you mean '{near[0]}'?" if near else ""
                raise ScenarioError(
                    f"{where}: unknown {kind} field '{name}'{hint} "
                    f"(allowed: {', '.join(fields)})")
            check_fields(value, fields[key], where, name, kind=kind)
        return
    origin = typing.get_origin(schema)
    if origin is list:
        if not isinstance(data, list):
            fail("a list")
        (item,) = typing.get_args(schema)
        for i, value in enumerate(data):
            check_fields(value, item, where, f"{path}[{i}]", kind=kind)
    elif origin is dict:
        if not isinstance(data, dict):
            fail("a mapping")
        _, item = typing.get_args(schema)
        for key, value in data.items():
            check_fields(value, item, where, f"{path}.{key}", kind=kind)
    elif origin is typing.Union:
        # A variant: the alternative its YAML tag names, untagged the first
        # (Drake's rule), or one of its plain types.
        options = [a for a in typing.get_args(schema) if a is not type(None)]
        if data is None and len(options) < len(typing.get_args(schema)):
            return
        structs = [o for o in options if schema_fields(o) is not None]
        tag = getattr(data, "tag", None)
        if tag is not None:
            named = [o for o in structs if o.__name__ == tag]
            if not named:
                raise ScenarioError(
                    f"{where}: {kind} field '{path}' has the tag !{tag} "
                    "(allowed: " + ", ".join(f"!{o.__name__}"
                                             for o in structs) + ")")
            return check_fields(dict(data), named[0], where, path,
                                kind=kind)
        if isinstance(data, dict) and structs:
            return check_fields(data, structs[0], where, path, kind=kind)
        plain = [o for o in options if o in _WANTED]
        if plain and not any(_type_ok(data, o) for o in plain):
            fail(" or ".join(_WANTED[o] for o in plain))
    elif schema in _WANTED and not _type_ok(data, schema):
        fail(_WANTED[schema])


class _TaggedLoader(yaml.SafeLoader):
    """PyYAML's safe loader, reading Drake's type tags (``!FovDegrees``)
    onto mappings; only used to check fields before Drake loads."""


class _Tagged(dict):
    """A mapping that had a YAML tag (``!IncKsfa {...}``): its ``tag``."""
    tag: str


def _tagged(loader, suffix, node):
    if isinstance(node, yaml.MappingNode):
        value = _Tagged(loader.construct_mapping(node, deep=True))
        value.tag = suffix
        return value
    if isinstance(node, yaml.SequenceNode):
        return loader.construct_sequence(node, deep=True)
    return loader.construct_scalar(node)


_TaggedLoader.add_multi_constructor("!", _tagged)


def read_text_file(name: str, *, kind: str = "scenario") -> str:
    """The UTF-8 text of a YAML file, or ``ScenarioError`` naming it."""
    path = pathlib.Path(name)
    where = f"{kind} file '{name}'"
    if path.is_dir():
        raise ScenarioError(f"{where} is a folder, not a file")
    if not path.is_file():
        raise ScenarioError(f"{where} does not exist")
    try:
        return path.read_text(encoding="utf-8")
    except UnicodeDecodeError as e:
        raise ScenarioError(f"{where} is not UTF-8 text (byte {e.start}): "
                            "is it a scenario YAML file?") from None
    except OSError as e:
        raise ScenarioError(f"{where} cannot be read: "
                            f"{e.strerror or e}") from None


def _tagged_mapping(tag: str, mapping: dict) -> "_Tagged":
    value = _Tagged(mapping)
    value.tag = tag
    return value


RETIRED_STSA_FIELDS = ("same_direction_tolerant_end_vigilance",
                       "rolled_view_as_own")


def upgrade_model_scenario(data: dict) -> dict:
    """A model file's scenario written before the scenario's blocks were
    typed (``stsp.features``, ``f5.model`` and ``perspectives[].kind`` as
    names, their settings beside them; view-tolerant features before
    they could read body parts; STSa's tests by declared relation), in
    today's fields; a newer one as it is."""
    stsp = data.get("stsp", {})
    if isinstance(stsp.get("features"), str):
        kind = stsp.pop("features")
        settings = {k: stsp.pop(k) for k in ("gamma", "max_dictionary",
                                             "ald_threshold", "max_rank")
                    if k in stsp}
        if kind == "inc_ksfa":
            settings.pop("max_rank", None)
            stsp["features"] = _tagged_mapping("IncKsfa", settings)
        else:
            stsp["features"] = _tagged_mapping(
                {"linear_sfa": "LinearSfa", "pca": "Pca"}[kind],
                {"max_rank": settings.get("max_rank", 60)})
    f5 = data.get("f5", {})
    if isinstance(f5.get("model"), str):
        kind = f5.pop("model")
        n_states = f5.pop("fixed_states", 10)
        settings = {k: f5.pop(k) for k in ("pi0", "a0") if k in f5}
        f5["model"] = (_tagged_mapping("FixedHmm", {"n_states": n_states})
                       if kind == "fixed_hmm" else
                       _tagged_mapping("TgarHmm", settings))
    stsa = data.get("stsa")
    if isinstance(stsa, dict):
        # Retired with routing from pixels: the tests no longer depend on
        # a camera's declared relation to the channel it is read through.
        for retired in RETIRED_STSA_FIELDS:
            stsa.pop(retired, None)
    variety = data.get("viewpoint_variety")
    if isinstance(variety, dict):
        # Written before the body-part input: its features read images.
        variety.setdefault("tolerant_input", "image")
    for i, p in enumerate(data.get("perspectives", [])):
        kind = p.pop("kind", "camera") if isinstance(p, dict) else "camera"
        if kind == "image_rotation":
            data["perspectives"][i] = _tagged_mapping("ImageRotation", {
                k: p[k] for k in ("name", "roll_deg", "trained") if k in p})
    return data


class _TaggedDumper(yaml.SafeDumper):
    """Writes ``_Tagged`` mappings back with their tags, for Drake."""


_TaggedDumper.add_representer(
    _Tagged, lambda dumper, value: dumper.represent_mapping(
        f"!{value.tag}", dict(value)))


def load_typed(schema, text: str, where: str, *, defaults=None,
               kind: str = "scenario"):
    """``text`` (YAML) as a ``schema`` object laid over ``defaults``: every
    field name and type checked first (``check_fields``), then read by
    Drake's ``yaml_load_typed``. Empty text gives ``defaults``. Raises
    ``ScenarioError`` naming ``where``."""
    defaults = schema() if defaults is None else defaults
    try:
        data = yaml.load(text, Loader=_TaggedLoader)
    except yaml.YAMLError as e:
        raise ScenarioError(f"{where} is not valid YAML: "
                            f"{str(e).splitlines()[0]}") from None
    if data is None:
        return defaults
    if not isinstance(data, dict):
        raise ScenarioError(f"{where} must hold a mapping of field names "
                            "to values")
    check_fields(data, schema, where, kind=kind)
    try:
        return yaml_load_typed(schema=schema, data=text, defaults=defaults)
    except (RuntimeError, ValueError, TypeError) as e:
        raise ScenarioError(f"{where}: {str(e).splitlines()[0]}") from None


def load_scenario(paths=(), *, overrides: str | None = None,
                  base: tuple[str, str] | None = None,
                  extra=()) -> Scenario:
    """Loads scenario files in order, each laid over the ones before.

    No path gives the built-in default scenario. ``overrides`` is YAML text
    laid over everything (the command line's ``--set``); ``base`` (what it
    is, YAML text) is laid first (a model file's scenario); ``extra``
    ((what it is, YAML text), ...) is laid last (a sweep's settings).
    """
    scenario = Scenario()
    if base:
        data = yaml.load(base[1], Loader=_TaggedLoader)
        if isinstance(data, dict):
            base = (base[0], yaml.dump(upgrade_model_scenario(data),
                                       Dumper=_TaggedDumper))
    sources = ([base] if base else []) + [
        (f"scenario file '{p}'", read_text_file(str(p))) for p in paths]
    if overrides is not None:
        sources.append(("--set", overrides))
    sources += list(extra)
    for where, text in sources:
        scenario = load_typed(Scenario, text, where, defaults=scenario)
    validate(scenario)
    return scenario
