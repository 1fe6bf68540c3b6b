"""SSP 1.0 import: a ``.ssp`` flattened into one scenario of FMU slaves.

A slave is named by its path of systems below the root system: component ``motor`` of the
nested system ``plant`` becomes slave ``"plant/motor"``. Every connector a connection touches
is a node: a component's connector, a system's own connector (the same node seen from inside
the system and, as ``element.connector``, from its parent) or an entry of a signal dictionary
(shared by every ``SignalDictionaryReference`` to it). Walking back from each component input
through the connections to a component output gives one scenario connection; the linear
transformations on the way compose into its gain and offset, and a unit conversion (both units
defined in ``ssd:Units`` with one dimension) is folded in unless ``suppressUnitConversion``.
Parameter bindings apply innermost first, so a system's binding overrides its components'.
"""

from __future__ import annotations

import atexit
import json
import logging
import shutil
import tempfile
import zipfile
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

from cosim.connections import Connection
from cosim.errors import ScenarioError
from cosim.scenario import Scenario
from cosim.ssp.common import (ANNOTATION, FMU_TYPE, NS, SCENARIO_ELEMENT, SSD, TYPES, Package, Units, q,
                              ssp_type)
from cosim.ssp.parameters import Parameter, read_binding

__all__ = ["load_ssp"]

log = logging.getLogger(__name__)

_KIND_CAUSALITY = {"input": ("input",), "output": ("output",), "parameter": ("parameter", "input"),
                   "calculatedParameter": ("calculatedParameter",)}


@dataclass
class _Port:
    """A connector: its declared SSP type and unit, and where it is declared."""

    kind: str
    type: str | None
    unit: str | None
    where: str


@dataclass
class _Component:
    slave: str
    fmu: Path
    variables: dict
    where: str
    params: dict[str, Any] = field(default_factory=dict)


@dataclass
class _Edge:
    start: tuple
    end: tuple
    factor: float
    offset: float
    suppress_units: bool
    where: str


def _connector(pkg: Package, c: Any) -> _Port:
    type_el = next((t for t in c if t.tag in {q("ssc", t_) for t_ in TYPES}), None)
    return _Port(c.get("kind"), type_el.tag.rsplit("}", 1)[-1] if type_el is not None else None,
                 type_el.get("unit") if type_el is not None else None, pkg.where(SSD, c))


class _Flattener:
    def __init__(self, pkg: Package, root: Any, unzip: Path) -> None:
        self.pkg, self.unzip = pkg, unzip
        self.units = Units()
        self.units.read(root)
        self.components: dict[str, _Component] = {}
        self.ports: dict[tuple, _Port] = {}
        self.edges: list[_Edge] = []
        self.bindings: list[tuple[tuple[str, ...], list[Parameter]]] = []   # (system path, values), innermost first
        self.systems: dict[tuple[str, ...], Any] = {}

    def where(self, element: Any) -> str:
        return self.pkg.where(SSD, element)

    # --- structure ---------------------------------------------------------------------------
    def system(self, el: Any, path: tuple[str, ...], dictionaries: dict[str, tuple]) -> None:
        self.systems[path] = el
        for c in el.iterfind("ssd:Connectors/ssd:Connector", NS):
            self.ports[("s", path, c.get("name"))] = _connector(self.pkg, c)
        scope = dict(dictionaries)
        for d in el.iterfind("ssd:SignalDictionaries/ssd:SignalDictionary", NS):
            scope[d.get("name")] = (path, d.get("name"))
            self.dictionary(d, path)
        refs: dict[str, tuple] = {}
        for e in el.iterfind("ssd:Elements/*", NS):
            name = e.get("name")
            if "/" in name or "." in name:
                raise ScenarioError(f"element name {name!r} must not contain '/' or '.' (slaves are named by their path)",
                                    self.where(e))
            tag = e.tag.rsplit("}", 1)[-1]
            if tag == "Component":
                self.component(e, path + (name,))
            elif tag == "System":
                self.system(e, path + (name,), scope)
            else:   # SignalDictionaryReference
                ref = scope.get(e.get("dictionary"))
                if ref is None:
                    raise ScenarioError(f"signal dictionary {e.get('dictionary')!r} of {name!r} is not defined in this "
                                        f"system or one around it (defined: {', '.join(sorted(scope)) or 'none'})",
                                        self.where(e))
                refs[name] = ref
        for x in el.iterfind("ssd:Connections/ssd:Connection", NS):
            start = self.node(path, x.get("startElement"), x.get("startConnector"), refs, x)
            end = self.node(path, x.get("endElement"), x.get("endConnector"), refs, x)
            t = x.find("ssc:LinearTransformation", NS)
            if t is None:
                t = x.find("ssd:LinearTransformation", NS)   # as some writers (fmpy) spell it
            other = next((c for c in x if c.tag.endswith("MappingTransformation")), None)
            if other is not None:
                raise ScenarioError(f"{other.tag.rsplit('}', 1)[-1]} on a connection is not supported "
                                    "(LinearTransformation is)", self.where(other))
            factor, offset = (float(t.get("factor", 1.0)), float(t.get("offset", 0.0))) if t is not None else (1.0, 0.0)
            self.edges.append(_Edge(start, end, factor, offset, x.get("suppressUnitConversion") in ("true", "1"),
                                    self.where(x)))
        values = [p for b in el.iterfind("ssd:ParameterBindings/ssd:ParameterBinding", NS)
                  for p in read_binding(self.pkg, b, self.units)]
        if values:
            self.bindings.append((path, values))

    def dictionary(self, d: Any, path: tuple[str, ...]) -> None:
        kind = d.get("type", "application/x-ssp-signal-dictionary")
        if kind != "application/x-ssp-signal-dictionary":
            raise ScenarioError(f"signal dictionary type {kind!r} is not supported", self.where(d))
        if d.get("source"):
            member = d.get("source").removeprefix("./")
            root = self.pkg.parse(member, "ssb", d, SSD)
        else:
            member, root = SSD, d.find("ssb:SignalDictionary", NS)
            if root is None:
                raise ScenarioError("a signal dictionary needs a source or an inline ssb:SignalDictionary", self.where(d))
        self.units.read(root)
        for entry in root.iterfind("ssb:DictionaryEntry", NS):
            port = _connector(self.pkg, entry)
            port.where = self.pkg.where(member, entry)
            self.ports[("d", path, d.get("name"), entry.get("name"))] = port

    def component(self, e: Any, path: tuple[str, ...]) -> None:
        from cosim.slaves.fmu import _variable, read_interface

        slave, where = "/".join(path), self.where(e)
        kind = e.get("type", FMU_TYPE)
        if kind != FMU_TYPE:
            raise ScenarioError(f"component {slave!r} is of type {kind!r}; only FMUs ({FMU_TYPE}) are supported", where)
        source = e.get("source", "")
        if "://" in source or source.startswith("/") or source.removeprefix("./") not in self.pkg.members:
            raise ScenarioError(f"component {slave!r}: source {source!r} is not a file in the package", where)
        fmu = self.unzip / source.removeprefix("./")
        try:
            md = read_interface(fmu)
        except ScenarioError as exc:
            raise ScenarioError(f"component {slave!r}: {exc.reason}", where) from None
        variables = {sv.name: _variable(sv) for sv in md.modelVariables}
        comp = self.components[slave] = _Component(slave, fmu, variables, where)
        for c in e.iterfind("ssd:Connectors/ssd:Connector", NS):
            port = _connector(self.pkg, c)
            var = variables.get(c.get("name"))
            if var is None:
                from cosim.system import suggest

                raise ScenarioError(f"component {slave!r}: connector {c.get('name')!r} is not a variable of "
                                    f"{fmu.name}{suggest(c.get('name'), list(variables))}", port.where)
            if port.kind in _KIND_CAUSALITY and var.causality not in _KIND_CAUSALITY[port.kind]:
                raise ScenarioError(f"component {slave!r}: connector {var.name!r} is of kind {port.kind!r} but the "
                                    f"variable's causality is {var.causality!r}", port.where)
            if port.type is not None and port.type != ssp_type(var):
                raise ScenarioError(f"component {slave!r}: connector {var.name!r} is declared {port.type} but the "
                                    f"variable is {var.declared_type}", port.where)
            port.type, port.unit = ssp_type(var), port.unit or var.unit or None
            self.ports[("c", slave, var.name)] = port
        for b in e.iterfind("ssd:ParameterBindings/ssd:ParameterBinding", NS):
            for p in read_binding(self.pkg, b, self.units):
                self.assign(comp, p.name, p)

    def node(self, path: tuple[str, ...], element: str | None, connector: str, refs: dict, x: Any) -> tuple:
        """The node of a connection's end inside the system at ``path``."""
        if element is None:
            key = ("s", path, connector)
        elif element in refs:
            key = ("d", *refs[element], connector)
        elif path + (element,) in self.systems:
            key = ("s", path + (element,), connector)
        elif "/".join(path + (element,)) in self.components:
            key = ("c", "/".join(path + (element,)), connector)
        else:
            raise ScenarioError(f"connection names element {element!r}, which is not in system "
                                f"{'/'.join(path) or 'the root'}", self.where(x))
        if key not in self.ports:
            owner = {"s": "system", "d": "signal dictionary", "c": "component"}[key[0]]
            raise ScenarioError(f"connection names connector {connector!r}, which the {owner} "
                                f"{element or '/'.join(path) or 'root'} does not declare", self.where(x))
        return key

    # --- parameters --------------------------------------------------------------------------
    def assign(self, comp: _Component, name: str, p: Parameter) -> None:
        var = comp.variables.get(name)
        if var is None:   # SSP: names that match no variable are ignored
            log.warning("%s: %s has no variable %r; the parameter is ignored", p.where, comp.slave, name)
            return
        value = p.value
        if p.unit and var.unit and p.unit != var.unit and isinstance(value, float):
            conv = p.units.conversion(p.unit, var.unit)
            if conv is None:
                raise ScenarioError(f"parameter {name!r} of {comp.slave!r} is in {p.unit!r}, the variable in "
                                    f"{var.unit!r}, and ssc:Units defines no conversion between them", p.where)
            value = conv[0] * value + conv[1]
        comp.params[name] = value

    def apply_system_bindings(self) -> None:
        """Hierarchical names (``element.variable``, ``sub.element.variable``) of system bindings."""
        for path, values in self.bindings:   # innermost systems first: a system appends after its children
            for p in values:
                comp, rest = self.resolve(path, p.name)
                if comp is None:
                    log.warning("%s: no element of system %s matches parameter %r; it is ignored",
                                p.where, "/".join(path) or "root", p.name)
                    continue
                self.assign(comp, rest, p)

    def resolve(self, path: tuple[str, ...], name: str) -> tuple[_Component | None, str]:
        head, sep, rest = name.partition(".")
        while sep:
            if "/".join(path + (head,)) in self.components:
                return self.components["/".join(path + (head,))], rest
            if path + (head,) in self.systems:
                return self.resolve(path + (head,), rest)
            break
        return None, name

    # --- connections -------------------------------------------------------------------------
    def connections(self) -> list[Connection]:
        into: dict[tuple, _Edge] = {}
        for e in self.edges:
            if e.end in into:
                raise ScenarioError(f"connector {_label(e.end)} is driven twice (first at {into[e.end].where})", e.where)
            into[e.end] = e
        out = []
        for key in [e.end for e in self.edges if e.end[0] == "c"]:   # document order
            gain, offset, node, seen, chain = 1.0, 0.0, key, {key}, []
            while node[0] != "c" or node == key:
                edge = into.get(node)
                if edge is None:
                    break
                chain.append(edge)
                gain, offset = gain * edge.factor, gain * edge.offset + offset
                node = edge.start
                if node in seen:
                    raise ScenarioError(f"connections form a cycle through {_label(node)}", edge.where)
                seen.add(node)
            if node[0] != "c":   # driven by nothing (an open system input): the FMU's start value holds
                log.debug("%s is not driven by a component", _label(key))
                continue
            src, dst = self.ports[node], self.ports[key]
            if self.ports[node].kind not in ("output", "calculatedParameter"):
                raise ScenarioError(f"{_label(node)} is of kind {src.kind!r}; a connection must start at an output",
                                    chain[-1].where)
            a, b = self.unit_conversion(src, dst, chain, f"{_label(node)} -> {_label(key)}")
            gain, offset = gain * a, gain * b + offset
            out.append(Connection(f"{node[1]}.{node[2]}", f"{key[1]}.{key[2]}", gain, offset, where=chain[0].where))
        return out

    def unit_conversion(self, src: _Port, dst: _Port, chain: list[_Edge], label: str) -> tuple[float, float]:
        """``(gain, offset)`` from the source's unit to the target's (ssc:Units), or (1, 0)."""
        if not src.unit or not dst.unit or src.unit == dst.unit or any(e.suppress_units for e in chain):
            return 1.0, 0.0
        conv = self.units.conversion(src.unit, dst.unit)
        if conv is None:
            raise ScenarioError(f"unit mismatch on {label}: the source is in {src.unit!r}, the target in {dst.unit!r}, and "
                                "ssd:Units defines no conversion between them (define both units, or set "
                                "suppressUnitConversion=\"true\" on the connection)", chain[0].where)
        return conv


def _label(node: tuple) -> str:
    if node[0] == "c":
        return f"{node[1]}.{node[2]}"
    if node[0] == "s":
        return f"system {'/'.join(node[1]) or 'root'} connector {node[2]!r}"
    return f"signal dictionary {node[2]!r} entry {node[3]!r}"


def load_ssp(path: str | Path) -> Scenario:
    """A scenario from a ``.ssp`` file (see :mod:`cosim.ssp`).

    Raises
    ------
    ScenarioError
        For a file that is not a valid SSP 1.0 package, or uses what the master does not
        support; the message says where (``system.ssp:SystemStructure.ssd:LINE``).
    """
    pkg = Package(path)
    root = pkg.parse(SSD, "ssd")
    unzip = Path(tempfile.mkdtemp(prefix="cosim_ssp_"))
    atexit.register(shutil.rmtree, unzip, ignore_errors=True)  # the FMUs are needed until the runs end
    with zipfile.ZipFile(pkg.path) as z:
        z.extractall(unzip)
    flat = _Flattener(pkg, root, unzip)
    flat.system(root.find("ssd:System", NS), (), {})
    flat.apply_system_bindings()
    connections = flat.connections()
    extra = {}
    for a in root.iterfind("ssd:Annotations/ssc:Annotation", NS):
        body = a.find(f"{{{SCENARIO_ELEMENT}}}scenario")
        if a.get("type") == ANNOTATION and body is not None:
            extra = json.loads(body.text or "{}")
    slaves = {}
    for name, comp in flat.components.items():
        slaves[name] = {"fmu": str(comp.fmu), **extra.get("slaves", {}).get(name, {})}
        if comp.params:
            slaves[name]["parameters"] = comp.params
    experiment = dict(extra.get("experiment", {}))
    de = root.find("ssd:DefaultExperiment", NS)
    if de is not None:
        for key, attr in (("start_time", "startTime"), ("stop_time", "stopTime")):
            if de.get(attr) is not None:
                experiment[key] = float(de.get(attr))
    data = {"title": extra.get("title", root.get("name") or pkg.path.stem), "slaves": slaves, "experiment": experiment,
            **{k: extra[k] for k in ("seed", "events", "outputs") if k in extra}}
    scenario = Scenario.from_dict(data, path=pkg.path)
    modes = extra.get("interpolation", {})
    where = f"{pkg.path.name}:SystemStructure.ssd ({ANNOTATION})"
    scenario.connections = ([replace(c, interpolation=modes.get(c.target)) for c in connections]
                            + [Connection(d["from"], d["to"], float(d.get("gain", 1.0)), float(d.get("offset", 0.0)),
                                          where=where, derivative=int(d["derivative"]))
                               for d in extra.get("derivative_connections", [])])
    return scenario
