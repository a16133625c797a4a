"""The one error bad scenario input raises, and the range check that
raises it."""

import math


class ScenarioError(ValueError):
    """A scenario file or field that cannot be used."""


def require(ok: bool, field: str, value, allowed: str) -> None:
    """Raises ``ScenarioError`` naming ``field``, ``value`` and what is
    ``allowed`` unless ``ok``."""
    if not ok:
        raise ScenarioError(
            f"scenario field '{field}' = {value!r} is out of range "
            f"(allowed: {allowed})")


def finite(x) -> bool:
    return isinstance(x, (int, float)) and math.isfinite(x)
