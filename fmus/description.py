"""``modelDescription.xml`` for FMI 2.0 and FMI 3.0 from the translated model."""

from __future__ import annotations

import datetime
import math
from xml.sax.saxutils import quoteattr

from fmus.translate import Model, Variable

__all__ = ["model_description"]

_TOOL = "gyrocosim fmus (modelica 0.0.205 front end, CasADi 3.8.2 code generation)"
_CATEGORIES = ("logStatusError", "logStatusWarning", "logAll")


def _num(value: float) -> str:
    return repr(float(value)) if math.isfinite(value) else ("INF" if value > 0 else "-INF")


def _attrs(pairs: list[tuple[str, object]]) -> str:
    return " ".join(f"{k}={quoteattr(str(v))}" for k, v in pairs if v is not None and v != "")


def _real_attrs(v: Variable, *, with_start: bool, vr_of_index: bool) -> list[tuple[str, object]]:
    pairs: list[tuple[str, object]] = [("unit", v.unit or None)]
    if v.minimum is not None:
        pairs.append(("min", _num(v.minimum)))
    if v.maximum is not None:
        pairs.append(("max", _num(v.maximum)))
    if v.nominal is not None:
        pairs.append(("nominal", _num(v.nominal)))
    if with_start and v.start is not None:
        pairs.append(("start", _num(v.start)))
    if v.derivative_of is not None:
        pairs.append(("derivative", v.derivative_of + 1 if vr_of_index else v.derivative_of))
    return pairs


def _has_start(v: Variable) -> bool:
    return v.causality in ("parameter", "input") or v.initial in ("exact", "approx")


def _typed_start(v: Variable) -> str:
    """start="..." of an Integer or Boolean variable (FMI writes Booleans as true/false)."""
    if v.start is None:
        return ""
    value = str(bool(v.start)).lower() if v.type == "Boolean" else str(int(v.start))
    return f" start={quoteattr(value)}"


def _string_attrs(model: Model, k: int) -> str:
    """The attributes of String parameter ``k`` (both FMI versions)."""
    p = model.strings[k]
    kind = [("causality", "local"), ("variability", "constant")] if p.constant else \
        [("causality", "parameter"), ("variability", "fixed")]
    return _attrs([("name", p.name), ("valueReference", model.string_vr(k)), ("description", p.description), *kind])


def _initial(v: Variable) -> str | None:
    return None if v.causality == "input" or (v.causality == "parameter") else v.initial


def _initial_unknowns(model: Model) -> list[Variable]:
    out = []
    for v in model.variables:
        if v.causality == "output" and v.initial in ("approx", "calculated"):
            out.append(v)
        elif v.causality == "calculatedParameter":
            out.append(v)
        elif v.segment in ("x", "dx") and v.initial in ("approx", "calculated"):
            out.append(v)
    return out


def _header(model: Model) -> list[str]:
    exp = model.experiment
    stamp = datetime.datetime.now(datetime.UTC).strftime("%Y-%m-%dT%H:%M:%SZ")
    units = sorted({v.unit for v in model.variables if v.unit})
    step = f" stepSize={quoteattr(_num(exp.interval))}" if exp.interval else ""
    lines = [
        "  <UnitDefinitions>" if units else "",
        *[f"    <Unit name={quoteattr(u)}/>" for u in units],
        "  </UnitDefinitions>" if units else "",
        "  <LogCategories>",
        *[f"    <Category name={quoteattr(c)}/>" for c in _CATEGORIES],
        "  </LogCategories>",
        f"  <DefaultExperiment startTime={quoteattr(_num(exp.start_time))} stopTime={quoteattr(_num(exp.stop_time))}"
        f" tolerance={quoteattr(_num(exp.tolerance))}{step}/>",
    ]
    return [line for line in lines if line]


def _bool(value: bool) -> str:
    return "true" if value else "false"


def _fmi2(model: Model, token: str, sources: list[str]) -> str:
    mid = model.name
    state = _bool(not model.delay_slots)  # the history of a delay() is not part of the FMU state
    caps = (f'canGetAndSetFMUstate="{state}" canSerializeFMUstate="{state}" canNotUseMemoryManagementFunctions="true" '
            'providesDirectionalDerivative="true"')
    files = [f for f in sources if f.endswith(".c")]

    def interface(tag: str, attrs: str) -> str:
        if not files:
            return f"  <{tag} {attrs}/>"
        listed = "".join(f"<File name={quoteattr(f)}/>" for f in files)
        return f"  <{tag} {attrs}>\n    <SourceFiles>{listed}</SourceFiles>\n  </{tag}>"
    lines = [
        '<?xml version="1.0" encoding="UTF-8"?>',
        f'<fmiModelDescription fmiVersion="2.0" {_attrs([("modelName", model.name), ("guid", token), ("description", model.description)])}'
        f' generationTool={quoteattr(_TOOL)} generationDateAndTime={quoteattr(datetime.datetime.now(datetime.UTC).strftime("%Y-%m-%dT%H:%M:%SZ"))}'
        f' variableNamingConvention="structured" numberOfEventIndicators="{model.sizes["g"]}">',
        # asserts are checked at completed integrator steps
        *([] if model.delay_slots else  # a delay() needs the steps of our own integrator (fmus.delays)
          [interface("ModelExchange", f'modelIdentifier={quoteattr(mid)} completedIntegratorStepNotNeeded='
                                      f'"{str(not model.asserts).lower()}" {caps}')]),
        interface("CoSimulation", f'modelIdentifier={quoteattr(mid)} canHandleVariableCommunicationStepSize="true" '
                                  f'canInterpolateInputs="true" {caps}'),
        *_header(model),
        "  <ModelVariables>",
    ]
    for v in model.variables:
        attrs = _attrs([("name", v.name), ("valueReference", v.vr), ("description", v.description),
                        ("causality", v.causality), ("variability", v.variability), ("initial", _initial(v))])
        real = _attrs(_real_attrs(v, with_start=_has_start(v), vr_of_index=True))
        lines.append(f"    <ScalarVariable {attrs}>")
        if v.type != "Real":
            lines.append(f"      <{v.type}{_typed_start(v)}/>")
        else:
            lines.append(f"      <Real {real}/>" if real else "      <Real/>")
        lines.append("    </ScalarVariable>")
    for k, p in enumerate(model.strings):
        attrs = _string_attrs(model, k)
        lines += [f"    <ScalarVariable {attrs}>", f"      <String start={quoteattr(p.value)}/>", "    </ScalarVariable>"]
    lines.append("  </ModelVariables>")
    lines.append("  <ModelStructure>")
    outputs = [v for v in model.variables if v.causality == "output"]
    derivs = [v for v in model.variables if v.segment == "dx"]
    for tag, group in (("Outputs", outputs), ("Derivatives", derivs), ("InitialUnknowns", _initial_unknowns(model))):
        if group:
            lines.append(f"    <{tag}>")
            for v in group:
                deps = model.dependencies.get(v.vr) if tag != "InitialUnknowns" else None
                extra = "" if deps is None else f' dependencies="{" ".join(str(d + 1) for d in deps)}"'
                lines.append(f'      <Unknown index="{v.vr + 1}"{extra}/>')
            lines.append(f"    </{tag}>")
    lines += ["  </ModelStructure>", "</fmiModelDescription>", ""]
    return "\n".join(lines)


def _fmi3(model: Model, token: str) -> str:
    mid = model.name
    state = _bool(not model.delay_slots)
    caps = f'canGetAndSetFMUState="{state}" canSerializeFMUState="{state}" providesDirectionalDerivatives="true"'
    time_vr = len(model.variables)
    lines = [
        '<?xml version="1.0" encoding="UTF-8"?>',
        f'<fmiModelDescription fmiVersion="3.0" {_attrs([("modelName", model.name), ("instantiationToken", token), ("description", model.description)])}'
        f' generationTool={quoteattr(_TOOL)} generationDateAndTime={quoteattr(datetime.datetime.now(datetime.UTC).strftime("%Y-%m-%dT%H:%M:%SZ"))}'
        ' variableNamingConvention="structured">',
        *([] if model.delay_slots else
          [f'  <ModelExchange modelIdentifier={quoteattr(mid)} needsCompletedIntegratorStep='
           f'"{str(bool(model.asserts)).lower()}" {caps}/>']),
        f'  <CoSimulation modelIdentifier={quoteattr(mid)} canHandleVariableCommunicationStepSize="true" {caps}/>',
        *_header(model),
        "  <ModelVariables>",
        f'    <Float64 name="time" valueReference="{time_vr}" causality="independent" variability="continuous" description="Simulation time"/>',
    ]
    for v in model.variables:
        attrs = _attrs([("name", v.name), ("valueReference", v.vr), ("description", v.description),
                        ("causality", v.causality), ("variability", v.variability), ("initial", _initial(v))])
        real = _attrs(_real_attrs(v, with_start=_has_start(v), vr_of_index=False))
        if v.type != "Real":
            tag = "Int32" if v.type == "Integer" else "Boolean"
            lines.append(f"    <{tag} {attrs}{_typed_start(v)}/>")
        else:
            lines.append(f"    <Float64 {attrs} {real}/>" if real else f"    <Float64 {attrs}/>")
    for k, p in enumerate(model.strings):
        attrs = _string_attrs(model, k)
        lines.append(f"    <String {attrs}><Start value={quoteattr(p.value)}/></String>")
    lines.append("  </ModelVariables>")
    lines.append("  <ModelStructure>")
    def deps(v: Variable) -> str:
        return f' dependencies="{" ".join(map(str, model.dependencies[v.vr]))}"' if v.vr in model.dependencies else ""

    lines += [f'    <Output valueReference="{v.vr}"{deps(v)}/>' for v in model.variables if v.causality == "output"]
    lines += [f'    <ContinuousStateDerivative valueReference="{v.vr}"{deps(v)}/>'
              for v in model.variables if v.segment == "dx"]
    lines += [f'    <InitialUnknown valueReference="{v.vr}"/>' for v in _initial_unknowns(model)]
    lines += [f'    <EventIndicator valueReference="{v.vr}"/>' for v in model.variables
              if v.name.startswith("_eventIndicator[")]
    lines += ["  </ModelStructure>", "</fmiModelDescription>", ""]
    return "\n".join(lines)


def build_description(model: Model, sources: list[str]) -> str:
    """FMI 3 ``sources/buildDescription.xml``: how an importer compiles the shipped sources."""
    files = "\n".join(f"      <SourceFile name={quoteattr(f)}/>" for f in sources if f.endswith(".c"))
    return (f'<?xml version="1.0" encoding="UTF-8"?>\n<fmiBuildDescription fmiVersion="3.0">\n'
            f'  <BuildConfiguration modelIdentifier={quoteattr(model.name)}>\n    <SourceFileSet language="C99">\n'
            f"{files}\n    </SourceFileSet>\n  </BuildConfiguration>\n</fmiBuildDescription>\n")


def model_description(model: Model, token: str, fmi_version: int, sources: list[str] = ()) -> str:
    """The ``modelDescription.xml`` text for FMI ``fmi_version`` (2 or 3).

    ``sources`` are the C files shipped under ``sources/`` (FMI 2 lists them here; FMI 3 in
    :func:`build_description`).
    """
    return _fmi2(model, token, list(sources)) if fmi_version == 2 else _fmi3(model, token)
