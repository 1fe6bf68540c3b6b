"""Parameter bindings of SSP 1.0: parameter sets (``.ssv``, or inline) and parameter mappings
(``.ssm``, or inline) with their transformations."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from cosim.errors import ScenarioError
from cosim.ssp.common import NS, SSD, Package, Units, q, typed_value

__all__ = ["Parameter", "read_binding"]


@dataclass
class Parameter:
    """One value of a binding, named as the bound element sees it (prefix and mapping applied)."""

    name: str
    value: Any
    unit: str | None
    units: Units
    where: str


def _member(pkg: Package, element: Any, at: str) -> str:
    """The package member a ``source`` attribute names (relative to the SSD, at the root)."""
    if element.get("sourceBase", "SSD") != "SSD":
        raise ScenarioError("sources inside a component (sourceBase = 'component') are not supported",
                            pkg.where(at, element))
    source = element.get("source")
    if "://" in source or source.startswith("/"):
        raise ScenarioError(f"source {source!r} is not a file in the package (only relative paths are supported)",
                            pkg.where(at, element))
    return source.removeprefix("./")


def _inline_or_source(pkg: Package, element: Any, at: str, kind: str, tag: str) -> tuple[Any, str]:
    """The ``ssv:ParameterSet``/``ssm:ParameterMapping`` of a binding part, and the member it is in."""
    if element.get("source"):
        member = _member(pkg, element, at)
        return pkg.parse(member, kind, element, at), member
    inline = element.find(f"{kind}:{tag}", NS)
    if inline is None:
        raise ScenarioError(f"neither a source nor an inline {kind}:{tag}", pkg.where(at, element))
    return inline, at


def _transform(pkg: Package, entry: Any, member: str):
    """The value transformation of a mapping entry, or None."""
    for tag in ("LinearTransformation", "BooleanMappingTransformation", "IntegerMappingTransformation",
                "EnumerationMappingTransformation"):
        t = entry.find(f"ssc:{tag}", NS)
        if t is None:
            continue
        where = pkg.where(member, t)
        if tag == "LinearTransformation":
            factor, offset = float(t.get("factor", 1.0)), float(t.get("offset", 0.0))

            def linear(value, where=where):
                if not isinstance(value, float):
                    raise ScenarioError(f"a linear transformation needs a Real parameter, got {value!r}", where)
                return factor * value + offset
            return linear
        parse = {"BooleanMappingTransformation": lambda s: s in ("true", "1"),
                 "IntegerMappingTransformation": int, "EnumerationMappingTransformation": str}[tag]
        table = {parse(m.get("source")): parse(m.get("target")) for m in t.iterfind("ssc:MapEntry", NS)}
        return lambda value, table=table: table.get(value, value)
    return None


def read_binding(pkg: Package, binding: Any, units: Units) -> list[Parameter]:
    """The values of one ``ssd:ParameterBinding``, named for the element it binds.

    The binding's ``prefix`` is prepended to every name of the parameter source, then the
    mapping (if any) renames and transforms the names it lists; the others keep their name.

    Parameters
    ----------
    pkg : Package
    binding : lxml element
        The ``ssd:ParameterBinding``.
    units : Units
        The SSD's unit definitions (a parameter set may add its own).
    """
    kind = binding.get("type", "application/x-ssp-parameter-set")
    if kind != "application/x-ssp-parameter-set":
        raise ScenarioError(f"parameter source type {kind!r} is not supported (application/x-ssp-parameter-set is)",
                            pkg.where(SSD, binding))
    if binding.get("source"):
        pset, member = _inline_or_source(pkg, binding, SSD, "ssv", "ParameterSet")
    else:
        values = binding.find("ssd:ParameterValues", NS)
        if values is None:
            raise ScenarioError("a parameter binding needs a source or ssd:ParameterValues", pkg.where(SSD, binding))
        pset, member = _inline_or_source(pkg, values, SSD, "ssv", "ParameterSet")
    own = Units()
    own.defs = dict(units.defs)
    own.read(pset)
    prefix = binding.get("prefix", "")
    mapping: dict[str, tuple[str, Any]] = {}
    m = binding.find("ssd:ParameterMapping", NS)
    if m is not None:
        kind = m.get("type", "application/x-ssp-parameter-mapping")
        if kind != "application/x-ssp-parameter-mapping":
            raise ScenarioError(f"parameter mapping type {kind!r} is not supported", pkg.where(SSD, m))
        root, m_member = _inline_or_source(pkg, m, SSD, "ssm", "ParameterMapping")
        for e in root.iterfind("ssm:MappingEntry", NS):
            mapping[e.get("source")] = (e.get("target"), _transform(pkg, e, m_member))
    out = []
    for p in pset.iterfind("ssv:Parameters/ssv:Parameter", NS):
        value_el = next(c for c in p if c.tag != q("ssv", "Annotations"))
        name, value = prefix + p.get("name"), typed_value(value_el)
        where = pkg.where(member, p)
        if name in mapping:
            name, transform = mapping[name]
            value = transform(value) if transform else value
        out.append(Parameter(name, value, value_el.get("unit"), own, where))
    return out
