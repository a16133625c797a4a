"""A demonstrator who is not the observer's twin: its colours and size.

The recall phase's partner may wear other colours (a colour per link, by
name or glob pattern) and be uniformly scaled about its torso (every
visual's size and origin, every joint's origin, its masses by s^3 and its
inertias by s^5, so its dynamics stay those of a body of that size). Its
torso stays on the stand where the twin's was, so the cameras, which look
at the chest, still fixate it. Pure XML (``xml.etree``).
"""

from __future__ import annotations

import fnmatch
import xml.etree.ElementTree as ET

DRAKE_NS = "http://drake.mit.edu"


def _numbers(text: str, factor: float) -> str:
    return " ".join(f"{factor * float(v):.9g}" for v in text.split())


def recolour(root: ET.Element, colours: dict) -> None:
    """Every visual colour of each link whose name matches a pattern of
    ``colours`` (glob -> rgba, the last matching pattern wins)."""
    for link in root.iter("link"):
        rgba = None
        for pattern, value in colours.items():
            if fnmatch.fnmatchcase(link.get("name"), pattern):
                rgba = value
        if rgba is not None:
            for colour in link.iter("color"):
                colour.set("rgba", " ".join(f"{float(c):g}" for c in rgba))


def rescale(root: ET.Element, scale: float) -> None:
    """The robot ``scale`` times as large about its root link."""
    for origin in root.iter("origin"):
        if origin.get("xyz"):
            origin.set("xyz", _numbers(origin.get("xyz"), scale))
    for element in root.iter():
        tag = element.tag.rsplit("}", 1)[-1]
        if tag == "box":
            element.set("size", _numbers(element.get("size"), scale))
        elif tag in ("cylinder", "capsule", "sphere"):
            for key in ("radius", "length"):
                if element.get(key) is not None:
                    element.set(key, _numbers(element.get(key), scale))
        elif tag == "mesh":
            element.set("scale", _numbers(element.get("scale", "1 1 1"),
                                          scale))
        elif tag == "mass":
            element.set("value", _numbers(element.get("value"), scale ** 3))
        elif tag == "inertia":
            for key, value in element.attrib.items():
                element.set(key, _numbers(value, scale ** 5))


def dressed(text: str, *, colours: dict | None = None,
            scale: float = 1.0) -> str:
    """URDF ``text`` recoloured (``recolour``) and scaled (``rescale``);
    the text itself when neither changes anything."""
    if not colours and scale == 1.0:
        return text
    ET.register_namespace("drake", DRAKE_NS)
    root = ET.fromstring(text)
    if colours:
        recolour(root, colours)
    if scale != 1.0:
        rescale(root, scale)
    return ET.tostring(root, encoding="unicode")
