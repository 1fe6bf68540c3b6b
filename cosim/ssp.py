"""System Structure Packages (SSP 1.0): a ``.ssp`` as a scenario, and a scenario as a ``.ssp``.

Import (:func:`load_ssp`, also ``python -m cosim run system.ssp``): the package is extracted to a
temporary folder; ``SystemStructure.ssd`` is read and validated against the SSP schemas by
fmpy's ``fmpy.ssp.ssd.read_ssd``; each FMU component becomes an FMU slave, each connection a
connection (its ``LinearTransformation`` the gain and offset), each parameter binding (inline or
a ``.ssv`` file) start values, and ``DefaultExperiment`` the start and stop times. What the SSD
does not hold (the communication step, interfaces, solver, outputs, events, seed) travels in an
annotation of type ``org.gyrocosim.scenario`` that :func:`save_ssp` writes; without it the
FMUs' default experiments apply.

Export (:func:`save_ssp`, ``python -m cosim export scenario.toml --out system.ssp``): FMU slaves
only (a Python block has no SSP form: a clear error), the FMUs copied to ``resources/``.

Not supported (a clear error): nested systems, connections to the system's own connectors,
signal dictionaries, parameter mappings, components that are not FMUs.
"""

from __future__ import annotations

import atexit
import json
import shutil
import tempfile
import zipfile
from pathlib import Path
from typing import Any
from xml.sax.saxutils import quoteattr

from cosim.errors import ScenarioError
from cosim.scenario import Scenario

__all__ = ["load_ssp", "save_ssp"]

NS = {"ssc": "http://ssp-standard.org/SSP1/SystemStructureCommon",
      "ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription",
      "ssv": "http://ssp-standard.org/SSP1/SystemStructureParameterValues"}
ANNOTATION = "org.gyrocosim.scenario"
_G = "urn:gyrocosim:scenario"  # the annotation's element: the JSON of what the SSD cannot hold
_FMU = "application/x-fmu-sharedlibrary"


def _value(p) -> Any:
    """A parameter of a parameter set as a Python value of its SSP type."""
    v = p.value
    if p.type == "Real":
        return float(v)
    if p.type in ("Integer", "Enumeration"):
        try:
            return int(v)
        except ValueError:  # an enumeration item by name
            return v
    if p.type == "Boolean":
        return v in ("true", "1")
    return v


def _unsupported(path: Path, what: str) -> ScenarioError:
    return ScenarioError(f"{what} is not supported in SSP import (the master reads one flat system of FMUs)", str(path))


def load_ssp(path: str | Path) -> Scenario:
    """A scenario from a ``.ssp`` file (see the module docstring).

    Raises
    ------
    ScenarioError
        For a file that is not a valid SSP, or uses what the master does not support.
    """
    from fmpy.ssp.ssd import Component, read_ssd
    from lxml import etree

    path = Path(path)
    if not path.is_file():
        raise ScenarioError(f"SSP file not found: {path}")
    try:
        ssd = read_ssd(str(path), validate=True)
        with zipfile.ZipFile(path) as z:
            root = etree.fromstring(z.read("SystemStructure.ssd"))
    except (zipfile.BadZipFile, KeyError, OSError) as exc:
        raise ScenarioError(f"not a System Structure Package: {exc}", str(path)) from None
    except Exception as exc:  # fmpy raises plain Exception with the schema errors
        raise ScenarioError(f"invalid SystemStructure.ssd: {exc}", str(path)) from None
    system = ssd.system
    if any(not isinstance(e, Component) for e in system.elements):
        raise _unsupported(path, "a nested system or a signal dictionary")
    unzip = Path(tempfile.mkdtemp(prefix="cosim_ssp_"))
    atexit.register(shutil.rmtree, unzip, ignore_errors=True)  # the FMUs are needed until the runs end
    with zipfile.ZipFile(path) as z:
        z.extractall(unzip)
    extra = {}
    for a in root.findall("ssd:Annotations/ssc:Annotation", NS):
        body = a.find(f"{{{_G}}}scenario")
        if a.get("type") == ANNOTATION and body is not None:
            extra = json.loads(body.text or "{}")
    slaves: dict[str, dict] = {}
    for c in system.elements:
        if c.type not in (None, _FMU):
            raise _unsupported(path, f"component {c.name!r} of type {c.type!r}")
        params: dict[str, Any] = {}
        for b in c.parameterBindings:
            if b.parameterMapping and any(m.mappingEntries for m in b.parameterMapping):
                raise _unsupported(path, f"the parameter mapping of component {c.name!r}")
            for ps in b.parameterValues:
                params.update({p.name: _value(p) for p in ps.parameters})
        slaves[c.name] = {"fmu": str(unzip / c.source), **extra.get("slaves", {}).get(c.name, {})}
        if params:
            slaves[c.name]["parameters"] = params
    conns = []
    for c, x in zip(system.connections, root.findall("ssd:System/ssd:Connections/ssd:Connection", NS)):
        if c.startElement is None or c.endElement is None:
            raise _unsupported(path, f"the connection to system connector {c.startConnector or c.endConnector!r}")
        conn = {"from": f"{c.startElement}.{c.startConnector}", "to": f"{c.endElement}.{c.endConnector}"}
        t = x.find("ssc:LinearTransformation", NS)
        if t is None:
            t = x.find("ssd:LinearTransformation", NS)  # as some writers (fmpy) spell it
        if t is not None:
            conn.update(gain=float(t.get("factor", 1.0)), offset=float(t.get("offset", 0.0)))
        conns.append(conn)
    experiment = dict(extra.get("experiment", {}))
    de = root.find("ssd:DefaultExperiment", NS)
    if de is not None:
        for key, attr in (("start_time", "startTime"), ("stop_time", "stopTime")):
            if de.get(attr) is not None:
                experiment[key] = float(de.get(attr))
    data = {"title": extra.get("title", ssd.name or path.stem), "slaves": slaves, "connections": conns,
            "experiment": experiment, **{k: extra[k] for k in ("seed", "events", "outputs") if k in extra}}
    return Scenario.from_dict(data, path=path)


_SSV_TYPE = {"Real": "Real", "Integer": "Integer", "Boolean": "Boolean", "String": "String", "Binary": "Binary"}


def _ssv_type(var) -> str:
    t = var.declared_type
    return "Enumeration" if t == "Enumeration" else _SSV_TYPE.get(var.type, "Real")


def _ssv_value(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return repr(value)
    if isinstance(value, bytes):
        return value.hex()
    return str(value)


def save_ssp(scenario: Scenario, path: str | Path) -> Path:
    """Write a scenario of FMU slaves as a ``.ssp`` (see the module docstring); returns the path.

    Raises
    ------
    ScenarioError
        When a slave is not an FMU.
    """
    from cosim.slaves.factory import open_fmu

    path = Path(path)
    where = lambda *p: scenario.where(*p)  # noqa: E731
    components, extra_slaves = [], {}
    uses: dict[str, set[str]] = {n: set() for n in scenario.slaves}
    for c in scenario.connections:
        uses[c.source.split(".", 1)[0]].add(c.source.split(".", 1)[1])
        uses[c.target.split(".", 1)[0]].add(c.target.split(".", 1)[1])
    for name, spec in scenario.slaves.items():
        if spec.fmu is None:
            raise ScenarioError(f"slave {name!r} is a Python block or instance; an SSP holds FMUs only", where("slaves", name))
        slave = open_fmu(name, spec.fmu, spec.interface)
        variables = slave.variables
        connectors = []
        for v in sorted(uses[name] | set(spec.parameters), key=list(variables).index):
            var = variables[v]
            kind = var.causality if var.causality in ("input", "output", "parameter", "calculatedParameter") else "output"
            connectors.append(f'<ssd:Connector name={quoteattr(v)} kind="{kind}"><ssc:{_ssv_type(var)}/></ssd:Connector>')
        params = "".join(f'<ssv:Parameter name={quoteattr(k)}><ssv:{_ssv_type(variables[k])} value={quoteattr(_ssv_value(v))}/>'
                         f"</ssv:Parameter>" for k, v in spec.parameters.items())
        bindings = (f'<ssd:ParameterBindings><ssd:ParameterBinding><ssd:ParameterValues>'
                    f'<ssv:ParameterSet version="1.0" name="{name}"><ssv:Parameters>{params}</ssv:Parameters>'
                    f"</ssv:ParameterSet></ssd:ParameterValues></ssd:ParameterBinding></ssd:ParameterBindings>") if params else ""
        components.append(f'<ssd:Component name={quoteattr(name)} type="{_FMU}" source="resources/{name}.fmu">'
                          f"<ssd:Connectors>{''.join(connectors)}</ssd:Connectors>{bindings}</ssd:Component>")
        keep = {k: getattr(spec, k) for k in ("interface", "step_size", "step_multiple", "direct_feedthrough", "tolerance")
                if getattr(spec, k) is not None}
        if spec.solver:
            keep["solver"] = spec.solver
        if keep:
            extra_slaves[name] = keep
    conns = []
    for c in scenario.connections:
        (sa, sc), (ta, tc) = c.source.split(".", 1), c.target.split(".", 1)
        lt = (f'<ssc:LinearTransformation factor="{c.gain!r}" offset="{c.offset!r}"/>'
              if (c.gain, c.offset) != (1.0, 0.0) else "")
        conns.append(f"<ssd:Connection startElement={quoteattr(sa)} startConnector={quoteattr(sc)} "
                     f"endElement={quoteattr(ta)} endConnector={quoteattr(tc)}>{lt}</ssd:Connection>")
    experiment = {k: getattr(scenario, k) for k in ("step_size", "output_interval") if getattr(scenario, k) is not None}
    extra = {"title": scenario.title, "seed": scenario.seed, "experiment": experiment, "slaves": extra_slaves}
    if scenario.outputs is not None:
        extra["outputs"] = {"variables": scenario.outputs, **({"plot": scenario.plot} if scenario.plot else {})}
    if scenario.events:
        extra["events"] = [{"time": e.time_ns / 1e9, "variable": e.variable, "value": e.value} for e in scenario.events]
    times = "".join(f' {attr}="{getattr(scenario, key)!r}"' for key, attr in (("start_time", "startTime"), ("stop_time", "stopTime"))
                    if getattr(scenario, key) is not None)
    ssd = (f'<?xml version="1.0" encoding="UTF-8"?>\n<ssd:SystemStructureDescription xmlns:ssc="{NS["ssc"]}" '
           f'xmlns:ssd="{NS["ssd"]}" xmlns:ssv="{NS["ssv"]}" version="1.0" name={quoteattr(scenario.title or path.stem)}>'
           f'<ssd:System name="system"><ssd:Elements>{"".join(components)}</ssd:Elements>'
           + (f'<ssd:Connections>{"".join(conns)}</ssd:Connections>' if conns else "") + "</ssd:System>"
           f"<ssd:DefaultExperiment{times}/>"
           f'<ssd:Annotations><ssc:Annotation type="{ANNOTATION}"><g:scenario xmlns:g="{_G}">'
           f"{_xml_text(json.dumps(extra))}</g:scenario></ssc:Annotation></ssd:Annotations>"
           "</ssd:SystemStructureDescription>\n")
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(".ssp.part")
    with zipfile.ZipFile(tmp, "w", zipfile.ZIP_DEFLATED) as z:
        z.writestr("SystemStructure.ssd", ssd)
        for name, spec in scenario.slaves.items():
            z.write(spec.fmu, f"resources/{name}.fmu")
    shutil.move(tmp, path)
    return path


def _xml_text(text: str) -> str:
    return text.replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;")
