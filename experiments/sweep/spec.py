"""Sweep files (TOML) and dicts: parse, validate against the scenario, and list the runs.

A sweep names what to run (``scenario = "file.toml"`` or ``run = "module:function"``), the
parameters to vary (lists or ranges), the seeds, the design (grid, random, Latin hypercube) and,
for scenarios, the metrics to compute from each run. :func:`load_sweep` refuses a sweep that
cannot run (unknown key, parameter, variable, metric or function; empty range) before anything
runs, with ``file:line`` and the nearest valid name. The format: ``README.md`` (section Sweeps).
"""

from __future__ import annotations

import importlib
import inspect
import itertools
import math
import os
import re
import tomllib
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from cosim.sourcemap import SourceMap
from cosim.system import suggest
from experiments.metrics import BUILTIN
from experiments.sweep.errors import SweepError

__all__ = ["Sweep", "Parameter", "Metric", "load_sweep", "load_callable"]

_TOP = {"name", "title", "scenario", "run", "stop_time", "seeds", "method", "samples", "sample_seed", "timeout",
        "timeseries", "parameters", "metrics", "constants", "base_dir"}
_RANGE = {"low", "high", "num"}
_METHODS = ("grid", "random", "lhs")
#: Columns of the runs table besides parameters and metrics (see experiments.sweep.table).
RESERVED = ("seed", "status", "error", "wall_s", "worker", "key")


@dataclass(frozen=True)
class Parameter:
    """One swept parameter: explicit ``values``, or a range ``low``..``high`` (``num`` points on a grid)."""

    name: str
    values: tuple | None = None
    low: float | None = None
    high: float | None = None
    num: int | None = None

    def grid(self) -> list:
        """The values on a grid: the list, or ``num`` evenly spaced points of the range."""
        if self.values is not None:
            return list(self.values)
        return [float(v) for v in np.linspace(self.low, self.high, self.num)]

    def at(self, u: float) -> Any:
        """The value at the unit-interval coordinate ``u`` (random and Latin-hypercube designs)."""
        if self.values is not None:
            return self.values[min(int(u * len(self.values)), len(self.values) - 1)]
        return float(self.low + u * (self.high - self.low))


@dataclass(frozen=True)
class Metric:
    """``name = { function = ..., variable = ..., <options> }`` of the ``[metrics]`` table."""

    name: str
    function: str
    variable: str | None
    options: dict[str, Any] = field(default_factory=dict)

    def resolve(self) -> Callable[..., float]:
        """The metric's function (built-in, or imported from ``package.module:function``)."""
        return BUILTIN.get(self.function) or load_callable(self.function)


@dataclass
class Sweep:
    """A parsed sweep. Build one with :func:`load_sweep` (a file or a dict)."""

    name: str
    scenario: Path | None = None
    run: str | None = None
    parameters: dict[str, Parameter] = field(default_factory=dict)
    metrics: dict[str, Metric] = field(default_factory=dict)
    constants: dict[str, Any] = field(default_factory=dict)
    seeds: list[int] = field(default_factory=lambda: [1])
    method: str = "grid"
    samples: int | None = None
    sample_seed: int = 0
    stop_time: float | None = None
    timeout: float | None = None
    timeseries: bool = False
    title: str = ""
    path: Path | None = None
    source: SourceMap | None = None

    def where(self, *path: Any, value: Any = None) -> str | None:
        """``file:line`` of a key path, or None for sweeps built in Python."""
        return self.source.where(path, value) if self.source else None

    def points(self) -> list[dict[str, Any]]:
        """The parameter points of the design (without seeds), in a stable order."""
        params = list(self.parameters.values())
        if not params:
            return [{}]
        if self.method == "grid":
            return [dict(zip(self.parameters, combo)) for combo in itertools.product(*(p.grid() for p in params))]
        if self.method == "random":
            u = np.random.default_rng(self.sample_seed).random((self.samples, len(params)))
        else:
            from scipy.stats import qmc

            u = qmc.LatinHypercube(d=len(params), seed=self.sample_seed).random(self.samples)
        return [{p.name: p.at(x) for p, x in zip(params, row)} for row in u]

    def runs(self) -> list[tuple[dict[str, Any], int]]:
        """Every run: each point with each seed."""
        return [(point, seed) for point in self.points() for seed in self.seeds]


def load_callable(ref: str, where: str | None = None, what: str = "function") -> Callable:
    """Import ``"package.module:function"``; a clear :class:`SweepError` when it is missing."""
    module_name, sep, attr = ref.partition(":")
    if not sep or not module_name or not attr:
        raise SweepError(f"{what} {ref!r} is not of the form 'package.module:function'", where)
    try:
        module = importlib.import_module(module_name)
    except ImportError as exc:
        raise SweepError(f"cannot import module {module_name!r} of {what} {ref!r}: {exc}", where) from None
    fn = getattr(module, attr, None)
    if not callable(fn):
        names = [n for n, v in vars(module).items() if callable(v) and not n.startswith("_") and inspect.isfunction(v)]
        raise SweepError(f"module {module_name!r} has no function {attr!r}{suggest(attr, names)}", where)
    return fn


def load_sweep(sweep: str | Path | Mapping[str, Any], *, base_dir: str | Path | None = None) -> Sweep:
    """Parse and validate a sweep.

    Parameters
    ----------
    sweep : path or dict
        A TOML file, or a dict with the same keys (relative paths resolved from ``base_dir``,
        or from the dict's ``base_dir`` key, else the current directory).
    base_dir : path, optional
        Folder that relative paths of a dict are resolved from.

    Returns
    -------
    Sweep

    Raises
    ------
    SweepError
        For anything that would make the sweep fail to run, with ``file:line`` where known.
    """
    if isinstance(sweep, Sweep):
        return sweep
    if isinstance(sweep, Mapping):
        data = dict(sweep)
        base = Path(base_dir if base_dir is not None else data.get("base_dir", "."))
        sw = _parse(data, base, name=str(data.get("name", "sweep")), path=None, source=None)
    else:
        path = Path(sweep)
        if not path.is_file():
            raise SweepError(f"sweep file not found: {path}")
        text = path.read_text()
        try:
            data = tomllib.loads(text)
        except tomllib.TOMLDecodeError as exc:
            line = re.search(r"at line (\d+)", str(exc))
            raise SweepError(f"invalid TOML: {exc}", f"{path}:{line.group(1)}" if line else str(path)) from None
        sw = _parse(data, path.parent, name=str(data.get("name", path.stem)), path=path,
                    source=SourceMap(text, str(path)))
    _check_target(sw)
    return sw


def _parse(data: Mapping[str, Any], base: Path, *, name: str, path: Path | None, source: SourceMap | None) -> Sweep:
    w = (lambda *p, value=None: source.where(p, value)) if source else (lambda *p, value=None: None)
    for k in data:
        if k not in _TOP:
            raise SweepError(f"unknown key {k!r} in the sweep{suggest(k, sorted(_TOP - {'base_dir'}))}", w(k))
    if ("scenario" in data) == ("run" in data):
        raise SweepError("a sweep needs exactly one of 'scenario = \"file.toml\"' or 'run = \"module:function\"'", w())
    method = data.get("method", "grid")
    if method not in _METHODS:
        raise SweepError(f"method must be one of {', '.join(_METHODS)}, got {method!r}{suggest(str(method), _METHODS)}",
                         w("method"))
    samples = data.get("samples")
    if method == "grid" and samples is not None:
        raise SweepError("'samples' applies to method = \"random\" or \"lhs\"; a grid runs every combination", w("samples"))
    if method != "grid" and (not isinstance(samples, int) or isinstance(samples, bool) or samples < 1):
        raise SweepError(f"method = {method!r} needs 'samples = N' (a positive integer), got {samples!r}", w("samples"))
    if not isinstance(data.get("constants", {}), Mapping):
        raise SweepError("[constants] must be a table of name = value", w("constants"))
    sw = Sweep(name=name, method=method, samples=samples, path=path, source=source, title=str(data.get("title", name)),
               scenario=Path(os.path.normpath(base / data["scenario"])) if "scenario" in data else None, run=data.get("run"),
               seeds=_seeds(data.get("seeds", 1), w("seeds")), sample_seed=_int(data.get("sample_seed", 0), "sample_seed", w),
               stop_time=_positive(data.get("stop_time"), "stop_time", w), timeout=_positive(data.get("timeout"), "timeout", w),
               timeseries=bool(data.get("timeseries", False)), constants=dict(data.get("constants", {})))
    params = data.get("parameters", {})
    if not isinstance(params, Mapping):
        raise SweepError("[parameters] must be a table of name = [values] or { low, high, num }", w("parameters"))
    for pname, spec in params.items():
        if pname in RESERVED:
            raise SweepError(f"{pname!r} cannot be a parameter name: the runs table has a column of that name "
                             f"({', '.join(RESERVED)})", w("parameters", pname))
        sw.parameters[pname] = _parameter(pname, spec, method, lambda *p, n=pname: w("parameters", n, *p))
        if pname in sw.constants:
            raise SweepError(f"{pname!r} is both swept and a constant", w("parameters", pname))
    metrics = data.get("metrics", {})
    if sw.run is not None and metrics:
        raise SweepError("a study function returns its own metrics; [metrics] applies to scenarios", w("metrics"))
    if not isinstance(metrics, Mapping):
        raise SweepError("[metrics] must be a table of name = { function, variable, options }", w("metrics"))
    for mname, spec in metrics.items():
        if mname in RESERVED or mname in sw.parameters:
            raise SweepError(f"{mname!r} cannot be a metric name: it is a column of the runs table already",
                             w("metrics", mname))
        sw.metrics[mname] = _metric(mname, spec, lambda *p, n=mname: w("metrics", n, *p))
    if sw.scenario is not None and not sw.metrics:
        raise SweepError("a scenario sweep needs a [metrics] table, e.g. rms_theta = { function = \"rms\", "
                         "variable = \"platform.theta\" }", w())
    return sw


def _int(value: Any, what: str, w: Callable) -> int:
    if not isinstance(value, int) or isinstance(value, bool):
        raise SweepError(f"{what} must be an integer, got {value!r}", w(what))
    return value


def _positive(value: Any, what: str, w: Callable) -> float | None:
    if value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not value > 0:
        raise SweepError(f"{what} must be a positive number of seconds, got {value!r}", w(what))
    return float(value)


def _seeds(value: Any, where: str | None) -> list[int]:
    if isinstance(value, int) and not isinstance(value, bool):
        if value < 1:
            raise SweepError(f"seeds = N needs N >= 1 (seeds 1..N), got {value}", where)
        return list(range(1, value + 1))
    if isinstance(value, list) and value and all(isinstance(s, int) and not isinstance(s, bool) for s in value):
        if len(set(value)) != len(value):
            raise SweepError(f"seeds lists a seed twice: {value}", where)
        return list(value)
    raise SweepError(f"seeds must be a count N (seeds 1..N) or a non-empty list of integers, got {value!r}", where)


def _parameter(name: str, spec: Any, method: str, w: Callable) -> Parameter:
    if isinstance(spec, list):
        if not spec:
            raise SweepError(f"parameter {name!r} has an empty list of values", w())
        bad = [v for v in spec if not isinstance(v, (int, float, str, bool))]
        if bad:
            raise SweepError(f"parameter {name!r}: values must be numbers, strings or booleans, got {bad[0]!r}", w())
        return Parameter(name, values=tuple(spec))
    if isinstance(spec, Mapping):
        for k in spec:
            if k not in _RANGE:
                raise SweepError(f"unknown key {k!r} in the range of {name!r}{suggest(k, sorted(_RANGE))}", w(k))
        for k in ("low", "high"):
            v = spec.get(k)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
                raise SweepError(f"range of {name!r} needs a finite number '{k}', got {v!r}", w(k) if k in spec else w())
        low, high, num = float(spec["low"]), float(spec["high"]), spec.get("num")
        if high < low or (high == low and method != "grid"):
            raise SweepError(f"range of {name!r} is empty: low = {low:g} must be below high = {high:g}", w())
        if method == "grid":
            if not isinstance(num, int) or isinstance(num, bool) or num < 1:
                raise SweepError(f"range of {name!r} on a grid needs 'num' (a positive integer), got {num!r}",
                                 w("num") if "num" in spec else w())
            if num > 1 and high == low:
                raise SweepError(f"range of {name!r} is empty: low = high = {low:g} with num = {num}", w())
        elif num is not None:
            raise SweepError(f"'num' of {name!r} applies to a grid; method = {method!r} draws 'samples' points", w("num"))
        return Parameter(name, low=low, high=high, num=num)
    raise SweepError(f"parameter {name!r} must be a list of values or a range {{ low = .., high = .., num = .. }}, "
                     f"got {spec!r}", w())


def _metric(name: str, spec: Any, w: Callable) -> Metric:
    if not isinstance(spec, Mapping) or "function" not in spec:
        raise SweepError(f"metric {name!r} must be a table {{ function = \"rms\", variable = \"slave.var\", ... }}; "
                         f"built-in functions: {', '.join(BUILTIN)}", w())
    fname = spec["function"]
    where = w("function")
    if not isinstance(fname, str):
        raise SweepError(f"metric {name!r}: function must be a name, got {fname!r}", where)
    if fname in BUILTIN:
        fn = BUILTIN[fname]
    elif ":" in fname:
        fn = load_callable(fname, where, what=f"function of metric {name!r}")
    else:
        raise SweepError(f"metric {name!r}: unknown function {fname!r}{suggest(fname, list(BUILTIN))} "
                         f"(built-in: {', '.join(BUILTIN)}; or 'package.module:function')", where)
    options = {k: v for k, v in spec.items() if k not in ("function", "variable")}
    variable = spec.get("variable")
    try:
        inspect.signature(fn).bind(None, variable, **options)
    except TypeError as exc:
        accepted = [p for p in inspect.signature(fn).parameters][2:]
        bad = next((k for k in options if k not in accepted), None)
        hint = f"unknown option {bad!r}{suggest(bad, accepted)}" if bad else str(exc)
        raise SweepError(f"metric {name!r} ({fname}): {hint}", w(bad) if bad else w())
    for k in ("after", "before"):
        v = options.get(k)
        if v is not None and (isinstance(v, bool) or not isinstance(v, (int, float))):
            raise SweepError(f"metric {name!r}: {k} must be a time in seconds, got {v!r}", w(k))
    if options.get("after") is not None and options.get("before") is not None and options["after"] > options["before"]:
        raise SweepError(f"metric {name!r}: empty window after = {options['after']} > before = {options['before']}", w("after"))
    return Metric(name, fname, variable, options)


def _check_target(sw: Sweep) -> None:
    """Check the swept names and metric variables against the scenario, or import the function."""
    if sw.run is not None:
        load_callable(sw.run, sw.where("run"), what="study function")
        return
    from cosim.api import prepare
    from cosim.errors import ScenarioError

    try:
        base = prepare(sw.scenario, stop_time=sw.stop_time, progress=False)
    except ScenarioError as exc:
        raise SweepError(f"scenario {sw.scenario}: {exc}", sw.where("scenario")) from None
    point = sw.points()[0]
    for pname in sw.parameters:
        try:
            prepare(sw.scenario, stop_time=sw.stop_time, start_values={pname: point[pname]}, progress=False)
        except ScenarioError as exc:
            raise SweepError(f"parameter {pname!r}: {exc.reason}", sw.where("parameters", pname)) from None
        _check_type(sw, base.system, pname)
    stop = base.stop_ns / 1e9
    start = base.start_ns / 1e9
    for m in sw.metrics.values():
        if m.variable is None:
            raise SweepError(f"metric {m.name!r} needs 'variable = \"slave.variable\"'", sw.where("metrics", m.name))
        try:
            base.system.variable(m.variable)
        except ScenarioError as exc:
            raise SweepError(f"metric {m.name!r}: {exc.reason}", sw.where("metrics", m.name, "variable")) from None
        after, before = m.options.get("after"), m.options.get("before")
        if (after is not None and after > stop) or (before is not None and before < start):
            raise SweepError(f"metric {m.name!r}: the window [{after}, {before}] s lies outside the run "
                             f"[{start:g}, {stop:g}] s", sw.where("metrics", m.name))


def _check_type(sw: Sweep, system: Any, pname: str) -> None:
    """Refuse values an FMU variable cannot take (a string for a Real) before the runs fail on it.

    Python blocks are left alone: their parameter types are whatever their constructor accepts.
    """
    from cosim.slaves.fmu import FmuSlave

    slave_name, _, var_name = pname.partition(".")
    slave = system.by_name[slave_name]
    if not isinstance(slave, FmuSlave):
        return
    kind = slave.variables[var_name].type
    number = lambda v: isinstance(v, (int, float)) and not isinstance(v, bool)  # noqa: E731
    ok = {"Real": number, "Integer": lambda v: number(v) and float(v).is_integer(),
          "Boolean": lambda v: isinstance(v, bool), "String": lambda v: isinstance(v, str)}.get(kind)
    p = sw.parameters[pname]
    for v in (p.values if p.values is not None else (p.low, p.high)):
        if ok is not None and not ok(v):
            raise SweepError(f"parameter {pname!r} is {kind} in {slave.path.name}; cannot set it to {v!r}",
                             sw.where("parameters", pname))
