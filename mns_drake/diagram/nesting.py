"""A sub-diagram built by its own builder and nested in the whole one (the
manipulation station's pattern): the scene, the brain and the logging of
``BuildMnsDiagram`` are each one block, whose ports are named for what
flows through them."""

from __future__ import annotations

from pydrake.systems.framework import DiagramBuilder


class Nested:
    """The builder of sub-diagram ``name``. A port of the outside enters
    it through an exported input named for what flows (``feed``); what the
    outside reads leaves it exported under a name (``export``); ``add_to``
    builds it into the outer builder and makes the wires ``feed`` asked
    for. Systems are added to ``builder``."""

    def __init__(self, name: str):
        self.name = name
        self.builder = DiagramBuilder()
        self._sources = {}          # exported input name -> outer port
        self._exported = {}         # exported output name -> inner port

    def feed(self, outer_port, inner_port, name: str) -> None:
        """``inner_port`` reads ``outer_port`` of the outside, through the
        input ``name``."""
        if name in self._sources:
            if self._sources[name] is not outer_port:
                raise ValueError(f"the {self.name}'s input {name!r} is fed "
                                 "twice")
            self.builder.ConnectInput(name, inner_port)
            return
        self.builder.ExportInput(inner_port, name)
        self._sources[name] = outer_port

    def export(self, inner_port, name: str) -> None:
        """``inner_port`` leaves the sub-diagram as its output ``name``."""
        if name in self._exported:
            if self._exported[name] is not inner_port:
                raise ValueError(f"the {self.name}'s output {name!r} is "
                                 "exported twice")
            return
        self.builder.ExportOutput(inner_port, name)
        self._exported[name] = inner_port

    def sources(self) -> list:
        """(input name, the port it is fed) of every input ``feed`` made."""
        return list(self._sources.items())

    def add_to(self, builder: DiagramBuilder, source=None):
        """Builds the sub-diagram, adds it to ``builder`` and feeds its
        inputs: each the port it was fed, or, given a ``source`` system,
        that system's output of the same name. Returns it."""
        system = builder.AddNamedSystem(self.name, self.builder.Build())
        for name, port in self._sources.items():
            builder.Connect(port if source is None else
                            source.GetOutputPort(name),
                            system.GetInputPort(name))
        return system
