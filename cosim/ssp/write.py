"""SSP 1.0 export: a scenario of FMU slaves as a ``.ssp``.

Each slave becomes a component with its FMU under ``resources/`` and its parameters as a
parameter set ``resources/<slave>.ssv``. Slaves named by a path (``"plant/motor"``, as
:mod:`cosim.ssp.read` names the components of nested systems) go into nested systems again; a
connection between two systems runs through an output connector of the source's systems up to
the innermost system holding both ends and an input connector of the target's systems down, the
gain and offset on the connection at that level. Where the FMUs' units of a connection differ,
the connection says ``suppressUnitConversion="true"``: the scenario's gain and offset are what
the user asked for. What the SSD cannot hold travels in the ``org.gyrocosim.scenario`` annotation.
"""

from __future__ import annotations

import json
import shutil
import zipfile
from dataclasses import dataclass, field
from pathlib import Path
from xml.sax.saxutils import escape, quoteattr

from cosim.errors import ScenarioError
from cosim.scenario import Scenario
from cosim.ssp.common import ANNOTATION, FMU_TYPE, NS, SCENARIO_ELEMENT, ssp_type, value_text

__all__ = ["save_ssp"]


@dataclass
class _System:
    connectors: dict[str, tuple[str, str]] = field(default_factory=dict)   # name -> (kind, SSP type)
    elements: list[str] = field(default_factory=list)   # slave names and subsystem names, in scenario order
    systems: dict[str, "_System"] = field(default_factory=dict)
    connections: list[str] = field(default_factory=list)


def _connection(start: tuple[str | None, str], end: tuple[str | None, str], extra: str = "", body: str = "") -> str:
    attrs = "".join(f" {k}={quoteattr(v)}" for k, v in (("startElement", start[0]), ("startConnector", start[1]),
                                                         ("endElement", end[0]), ("endConnector", end[1])) if v is not None)
    return f"<ssd:Connection{attrs}{extra}>{body}</ssd:Connection>"


class _Writer:
    def __init__(self, scenario: Scenario) -> None:
        from cosim.slaves.factory import open_fmu

        self.scenario = scenario
        self.root = _System()
        self.variables = {}
        for name, spec in scenario.slaves.items():
            if spec.fmu is None:
                raise ScenarioError(f"slave {name!r} is a Python block or instance; an SSP holds FMUs only",
                                    scenario.where("slaves", name))
            if any(not part for part in name.split("/")):
                raise ScenarioError(f"slave name {name!r} has an empty part between '/'", scenario.where("slaves", name))
            self.variables[name] = open_fmu(name, spec.fmu, spec.interface).variables
            self.system(name.split("/")[:-1]).elements.append(name)
        self.uses: dict[str, list[str]] = {n: [] for n in scenario.slaves}
        for c in scenario.connections:
            for slave, var in ((c.source_slave, c.source_variable), (c.target_slave, c.target_variable)):
                if var not in self.uses[slave]:
                    self.uses[slave].append(var)
            if not c.derivative:  # an SSD connection carries a value: derivatives go into the annotation
                self.route(c)

    def system(self, path: list[str]) -> _System:
        s = self.root
        for part in path:
            if part not in s.systems:
                s.systems[part] = _System()
                s.elements.append(part)
            s = s.systems[part]
        return s

    def route(self, c) -> None:
        """Connections for one scenario connection, through the system connectors on its way."""
        src, dst = c.source_slave.split("/"), c.target_slave.split("/")
        common = 0
        while common < min(len(src), len(dst)) - 1 and src[common] == dst[common]:
            common += 1
        kind = ssp_type(self.variables[c.source_slave][c.source_variable])
        # up from the source: (element, connector) as seen from the system one level up
        end: tuple[str | None, str] = (src[-1], c.source_variable)
        for level in range(len(src) - 1, common, -1):
            name = f"{'/'.join(src[level:])}.{c.source_variable}"
            s = self.system(src[:level])
            if name not in s.connectors:
                s.connectors[name] = ("output", kind)
                s.connections.append(_connection(end, (None, name)))
            end = (src[level - 1], name)
        start = end
        # down to the target, innermost last
        end = (dst[-1], c.target_variable)
        downs = []
        for level in range(len(dst) - 1, common, -1):
            name = f"{'/'.join(dst[level:])}.{c.target_variable}"
            self.system(dst[:level]).connectors[name] = ("input", kind)
            downs.append((dst[:level], (None, name), end))
            end = (dst[level - 1], name)
        units = {self.variables[c.source_slave][c.source_variable].unit, self.variables[c.target_slave][c.target_variable].unit}
        extra = ' suppressUnitConversion="true"' if len(units - {""}) > 1 else ""
        body = (f'<ssc:LinearTransformation factor="{c.gain!r}" offset="{c.offset!r}"/>'
                if (c.gain, c.offset) != (1.0, 0.0) else "")
        self.system(src[:common]).connections.append(_connection(start, end, extra, body))
        for path, a, b in downs:
            self.system(path).connections.append(_connection(a, b))

    def component(self, name: str) -> str:
        spec, variables = self.scenario.slaves[name], self.variables[name]
        connectors = []
        for v in sorted(set(self.uses[name]) | set(spec.parameters), key=list(variables).index):
            var = variables[v]
            kind = var.causality if var.causality in ("input", "output", "parameter", "calculatedParameter") else "output"
            unit = f" unit={quoteattr(var.unit)}" if var.unit and ssp_type(var) == "Real" else ""
            connectors.append(f'<ssd:Connector name={quoteattr(v)} kind="{kind}"><ssc:{ssp_type(var)}{unit}/></ssd:Connector>')
        bindings = (f'<ssd:ParameterBindings><ssd:ParameterBinding source="{self.ssv_name(name)}"/></ssd:ParameterBindings>'
                    if spec.parameters else "")
        return (f'<ssd:Component name={quoteattr(name.rsplit("/", 1)[-1])} type="{FMU_TYPE}" '
                f'source="resources/{name}.fmu"><ssd:Connectors>{"".join(connectors)}</ssd:Connectors>{bindings}</ssd:Component>')

    @staticmethod
    def ssv_name(name: str) -> str:
        return f"resources/{name}.ssv"

    def ssv(self, name: str) -> str:
        variables = self.variables[name]
        params = "".join(f'<ssv:Parameter name={quoteattr(k)}><ssv:{ssp_type(variables[k])} value={quoteattr(value_text(v))}/>'
                         "</ssv:Parameter>" for k, v in self.scenario.slaves[name].parameters.items())
        return (f'<?xml version="1.0" encoding="UTF-8"?>\n<ssv:ParameterSet xmlns:ssv="{NS["ssv"]}" version="1.0" '
                f"name={quoteattr(name)}><ssv:Parameters>{params}</ssv:Parameters></ssv:ParameterSet>\n")

    def system_xml(self, name: str, s: _System) -> str:
        conns = "".join(f'<ssd:Connector name={quoteattr(n)} kind="{k}"><ssc:{t}/></ssd:Connector>'
                        for n, (k, t) in s.connectors.items())
        elements = [self.system_xml(e, s.systems[e]) if e in s.systems else self.component(e) for e in s.elements]
        return (f"<ssd:System name={quoteattr(name)}>" + (f"<ssd:Connectors>{conns}</ssd:Connectors>" if conns else "")
                + (f"<ssd:Elements>{''.join(elements)}</ssd:Elements>" if elements else "")
                + (f"<ssd:Connections>{''.join(s.connections)}</ssd:Connections>" if s.connections else "")
                + "</ssd:System>")


def save_ssp(scenario: Scenario, path: str | Path) -> Path:
    """Write a scenario of FMU slaves as a ``.ssp`` (see :mod:`cosim.ssp.write`); returns the path.

    Raises
    ------
    ScenarioError
        When a slave is not an FMU.
    """
    path = Path(path)
    w = _Writer(scenario)
    extra_slaves = {}
    for name, spec in scenario.slaves.items():
        keep = {k: getattr(spec, k) for k in ("interface", "step_size", "step_multiple", "direct_feedthrough", "tolerance")
                if getattr(spec, k) is not None}
        if spec.solver:
            keep["solver"] = spec.solver
        if keep:
            extra_slaves[name] = keep
    experiment = {k: getattr(scenario, k) for k in ("step_size", "output_interval") if getattr(scenario, k) is not None}
    if scenario.loops:
        experiment["algebraic_loops"] = scenario.loops
    extra = {"title": scenario.title, "seed": scenario.seed, "experiment": experiment, "slaves": extra_slaves}
    if scenario.outputs is not None:
        extra["outputs"] = {"variables": scenario.outputs, **({"plot": scenario.plot} if scenario.plot else {})}
    derivatives = [{"from": c.source, "to": c.target, "derivative": c.derivative, "gain": c.gain, "offset": c.offset}
                   for c in scenario.connections if c.derivative]
    if derivatives:
        extra["derivative_connections"] = derivatives
    interpolation = {c.target: c.interpolation for c in scenario.connections if c.interpolation}
    if interpolation:
        extra["interpolation"] = interpolation
    if scenario.events:
        extra["events"] = [{"time": e.time_ns / 1e9, "variable": e.variable, "value": e.value} for e in scenario.events]
    times = "".join(f' {attr}="{getattr(scenario, key)!r}"' for key, attr in (("start_time", "startTime"), ("stop_time", "stopTime"))
                    if getattr(scenario, key) is not None)
    ssd = (f'<?xml version="1.0" encoding="UTF-8"?>\n<ssd:SystemStructureDescription xmlns:ssc="{NS["ssc"]}" '
           f'xmlns:ssd="{NS["ssd"]}" version="1.0" name={quoteattr(scenario.title or path.stem)}>'
           + w.system_xml("system", w.root) + f"<ssd:DefaultExperiment{times}/>"
           f'<ssd:Annotations><ssc:Annotation type="{ANNOTATION}"><g:scenario xmlns:g="{SCENARIO_ELEMENT}">'
           f"{escape(json.dumps(extra))}</g:scenario></ssc:Annotation></ssd:Annotations>"
           "</ssd:SystemStructureDescription>\n")
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(".ssp.part")
    with zipfile.ZipFile(tmp, "w", zipfile.ZIP_DEFLATED) as z:
        z.writestr("SystemStructure.ssd", ssd)
        for name, spec in scenario.slaves.items():
            z.write(spec.fmu, f"resources/{name}.fmu")
            if spec.parameters:
                z.writestr(w.ssv_name(name), w.ssv(name))
    shutil.move(tmp, path)
    return path
