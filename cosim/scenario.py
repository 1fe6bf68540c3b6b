"""Scenario files (TOML): which slaves, how they connect, parameters, times, events, outputs.

See ``docs/cosim.md`` for the format. :func:`load_scenario` parses and checks the file's
shape (unknown keys are errors with suggestions); :func:`build` turns a :class:`Scenario`
into a validated :class:`~cosim.system.System` and the arguments of an
:class:`~cosim.execution.Execution`, reporting every mistake with ``file:line``.
"""

from __future__ import annotations

import logging
import tomllib
from collections.abc import Mapping
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any

from cosim.connections import Connection, split_ref
from cosim.errors import ScenarioError
from cosim.loops import LoopOptions
from cosim.manipulators import Event
from cosim.slaves.base import Slave
from cosim.slaves.factory import KINDS, make_slave
from cosim.sourcemap import SourceMap
from cosim.system import System, suggest
from cosim.timebase import to_ns

__all__ = ["Scenario", "SlaveSpec", "load_scenario", "build"]

log = logging.getLogger(__name__)

_TOP = {"title", "description", "seed", "experiment", "slaves", "connections", "events", "outputs"}
_EXPERIMENT = {"start_time", "stop_time", "step_size", "output_interval", "real_time", "algebraic_loops"}
_LOOPS = {f.name for f in fields(LoopOptions)}
_SERIAL = ("serial", "like", "baudrate", "link_timeout")   # a device instead of an FMU (cosim.hil)
_SLAVE = {"fmu", "block", "interface", "parameters", "step_size", "step_multiple", "direct_feedthrough", "solver",
          "tolerance", "debug_logging", *_SERIAL}
_CONNECTION = {"from", "to", "gain", "offset", "interpolation", "derivative"}
_EVENT = {"time", "variable", "value"}
_OUTPUTS = {"variables", "plot", "interval"}


@dataclass
class SlaveSpec:
    """One ``[slaves.<name>]`` table."""

    name: str
    fmu: Path | None = None
    block: str | None = None
    instance: Slave | None = None
    interface: str | None = None
    parameters: dict[str, Any] = field(default_factory=dict)
    step_size: float | None = None
    step_multiple: int | None = None
    direct_feedthrough: bool | None = None
    solver: dict[str, Any] = field(default_factory=dict)
    tolerance: float | None = None
    debug_logging: bool = False
    serial: dict[str, Any] | None = None   # serial, like, baudrate, link_timeout: see cosim.hil.scenario


@dataclass
class Scenario:
    """A parsed scenario. Build one with :func:`load_scenario` or :meth:`from_dict`."""

    slaves: dict[str, SlaveSpec]
    connections: list[Connection] = field(default_factory=list)
    events: list[Event] = field(default_factory=list)
    start_time: float | None = None
    stop_time: float | None = None
    step_size: float | None = None
    output_interval: float | None = None
    real_time: bool | float = False
    loops: dict[str, Any] = field(default_factory=dict)   # LoopOptions keywords
    outputs: list[str] | None = None
    plot: list[str] | None = None
    seed: int = 0
    title: str = ""
    path: Path | None = None
    source: SourceMap | None = None

    def where(self, *path: Any, value: Any = None) -> str | None:
        """``file:line`` of a key path, or None for scenarios built in Python."""
        return self.source.where(path, value) if self.source else None

    @classmethod
    def from_dict(cls, data: Mapping[str, Any], *, base_dir: str | Path = ".", path: Path | None = None,
                  source: SourceMap | None = None) -> "Scenario":
        """Scenario from a dict with the TOML layout.

        In Python a slave table may hold ``instance = <Slave>`` instead of ``fmu``/``block``.
        """
        base = Path(base_dir)
        w = (lambda *p, value=None: source.where(p, value)) if source else (lambda *p, value=None: None)
        _keys(data, _TOP, "the scenario", lambda k: w(k))
        exp = data.get("experiment", {})
        _keys(exp, _EXPERIMENT, "[experiment]", lambda k: w("experiment", k))
        slaves: dict[str, SlaveSpec] = {}
        raw_slaves = data.get("slaves", {})
        if not raw_slaves:
            raise ScenarioError("the scenario has no [slaves.<name>] table", w())
        for name, t in raw_slaves.items():
            where = w("slaves", name)
            if not isinstance(t, Mapping):
                raise ScenarioError(f"slaves.{name} must be a table", where)
            _keys(t, _SLAVE | {"instance"}, f"[slaves.{name}]", lambda k, name=name: w("slaves", name, k))
            kinds = [k for k in KINDS if k in t]
            if len(kinds) != 1:
                raise ScenarioError(f"slave {name!r} needs exactly one of 'fmu = \"path.fmu\"', 'block = \"package.module.Class\"' "
                                    f"or 'serial = \"/dev/ttyUSB0\"'", where)
            fmu = t.get("fmu")
            serial = {k: t[k] for k in _SERIAL if k in t} if "serial" in t else None
            if serial is None and any(k in t for k in _SERIAL):
                raise ScenarioError(f"{', '.join(k for k in _SERIAL if k in t)} of slave {name!r} need 'serial = \"PORT\"'", where)
            if serial and "like" in serial:
                serial["like"] = base / serial["like"]
            slaves[name] = SlaveSpec(
                name, fmu=(base / fmu) if fmu else None, block=t.get("block"), instance=t.get("instance"),
                interface=t.get("interface"), parameters=dict(t.get("parameters", {})), step_size=t.get("step_size"),
                step_multiple=t.get("step_multiple"), direct_feedthrough=t.get("direct_feedthrough"),
                solver=dict(t.get("solver", {})), tolerance=t.get("tolerance"), debug_logging=bool(t.get("debug_logging", False)),
                serial=serial)
        conns = []
        for i, c in enumerate(data.get("connections", [])):
            where = w("connections", i, "from", value=c.get("from"))
            _keys(c, _CONNECTION, "[[connections]]", where)
            for key in ("from", "to"):
                if key not in c:
                    raise ScenarioError(f"connection needs '{key} = \"slave.variable\"'", where)
            order = c.get("derivative", 0)
            if isinstance(order, bool) or not isinstance(order, int) or order < 0:
                raise ScenarioError(f"derivative must be a whole number >= 0 (1: the input's first time derivative), "
                                    f"got {order!r}", where)
            conns.append(Connection(c["from"], c["to"], float(c.get("gain", 1.0)), float(c.get("offset", 0.0)),
                                    c.get("interpolation"), where, order))
        events = []
        for i, e in enumerate(data.get("events", [])):
            where = w("events", i, "variable", value=e.get("variable"))
            _keys(e, _EVENT, "[[events]]", where)
            if not {"time", "variable", "value"} <= set(e):
                raise ScenarioError("an event needs time, variable and value", where)
            events.append(Event(_ns(e["time"], "event time", where), e["variable"], e["value"], where))
        loops = exp.get("algebraic_loops", {})
        if not isinstance(loops, Mapping):
            raise ScenarioError("[experiment] algebraic_loops must be a table", w("experiment", "algebraic_loops"))
        _keys(loops, _LOOPS, "[experiment.algebraic_loops]", lambda k: w("experiment", "algebraic_loops", k))
        try:
            LoopOptions(**loops)
        except ScenarioError as exc:
            raise ScenarioError(exc.reason, w("experiment", "algebraic_loops")) from None
        out = data.get("outputs", {})
        _keys(out, _OUTPUTS, "[outputs]", lambda k: w("outputs", k))
        return cls(
            slaves=slaves, connections=conns, events=events,
            start_time=exp.get("start_time"), stop_time=exp.get("stop_time"), step_size=exp.get("step_size"),
            output_interval=exp.get("output_interval", out.get("interval")), real_time=exp.get("real_time", False),
            loops=dict(loops), outputs=out.get("variables"), plot=out.get("plot"), seed=int(data.get("seed", 0)),
            title=data.get("title", path.stem if path else ""), path=path, source=source)


def _keys(table: Mapping[str, Any], allowed: set[str], what: str, where: Any) -> None:
    """Reject unknown keys; ``where(key)`` (or a fixed string) locates the offending line."""
    for k in table:
        if k not in allowed:
            loc = where(k) if callable(where) else where
            raise ScenarioError(f"unknown key {k!r} in {what}{suggest(k, sorted(allowed))}", loc)


def _ns(value: Any, what: str, where: str | None) -> int:
    try:
        return to_ns(value, what)
    except (TypeError, ValueError) as exc:
        raise ScenarioError(str(exc), where) from None


def load_scenario(path: str | Path) -> Scenario:
    """Read a TOML scenario; relative FMU paths are relative to the file."""
    path = Path(path)
    if not path.is_file():
        raise ScenarioError(f"scenario file not found: {path}")
    text = path.read_text()
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(f"invalid TOML: {exc}", str(path)) from exc
    return Scenario.from_dict(data, base_dir=path.parent, path=path, source=SourceMap(text, str(path)))


def apply_overrides(scenario: Scenario, values: Mapping[str, Any]) -> None:
    """Merge ``{"slave.var": value}`` (``--set``, ``start_values``) into slave parameters."""
    for ref, v in values.items():
        sname, var = split_ref(ref)
        if sname not in scenario.slaves:
            raise ScenarioError(f"--set {ref}: unknown slave {sname!r}{suggest(sname, list(scenario.slaves))}")
        scenario.slaves[sname].parameters[var] = v


def build(scenario: Scenario, *, stop_time: float | None = None, step_size: float | None = None,
          start_time: float | None = None) -> tuple[System, dict[str, Any]]:
    """Create the slaves and validate the system.

    Returns
    -------
    system : System
    settings : dict
        ``start_ns``, ``stop_ns``, ``output_interval_ns`` and the other
        :class:`~cosim.execution.Execution` keyword arguments taken from the scenario.
    """
    slaves = [make_slave(spec, lambda *path, value=None: scenario.where(*path, value=value), scenario)
              for spec in scenario.slaves.values()]
    de = next((d for d in (s.default_experiment() for s in slaves) if d), {}) or {}
    start = start_time if start_time is not None else scenario.start_time if scenario.start_time is not None else de.get("start", 0.0)
    stop = stop_time if stop_time is not None else scenario.stop_time if scenario.stop_time is not None else de.get("stop")
    step = step_size if step_size is not None else scenario.step_size if scenario.step_size is not None else de.get("step")
    if stop is None:
        raise ScenarioError("no stop time: set [experiment] stop_time (no FMU has a default experiment)", scenario.where("experiment"))
    if step is None:
        raise ScenarioError("no communication step: set [experiment] step_size", scenario.where("experiment"))
    step_ns = _ns(step, "step_size", scenario.where("experiment", "step_size"))
    slave_steps = {}
    for spec in scenario.slaves.values():
        if spec.step_size is not None and spec.step_multiple is not None:
            raise ScenarioError(f"slave {spec.name!r}: give step_size or step_multiple, not both", scenario.where("slaves", spec.name))
        if spec.step_size is not None:
            slave_steps[spec.name] = _ns(spec.step_size, f"step_size of {spec.name}", scenario.where("slaves", spec.name, "step_size"))
        elif spec.step_multiple is not None:
            if not isinstance(spec.step_multiple, int) or spec.step_multiple < 1:
                raise ScenarioError(f"step_multiple must be a positive integer, got {spec.step_multiple!r}",
                                    scenario.where("slaves", spec.name, "step_multiple"))
            slave_steps[spec.name] = spec.step_multiple * step_ns
        if spec.name in slave_steps and slave_steps[spec.name] % step_ns:
            raise ScenarioError(
                f"step {spec.step_size} s of slave {spec.name!r} is not a whole multiple of the communication step "
                f"{step_ns / 1e9:.9g} s (set [experiment] step_size to a divisor, or use step_multiple)",
                scenario.where("slaves", spec.name, "step_size"))
    feed = {n: s.direct_feedthrough for n, s in scenario.slaves.items() if s.direct_feedthrough is not None}
    where = {n: scenario.where("slaves", n) for n in scenario.slaves}
    where = {k: v for k, v in where.items() if v}
    system = System(slaves, scenario.connections, step_ns, slave_steps, feed, where)
    interval = scenario.output_interval
    settings = dict(
        start_ns=_ns(start, "start_time", scenario.where("experiment", "start_time")),
        stop_ns=_ns(stop, "stop_time", scenario.where("experiment", "stop_time")),
        output_interval_ns=_ns(interval, "output_interval", scenario.where("experiment", "output_interval")) if interval else None,
        outputs=scenario.outputs, events=scenario.events, seed=scenario.seed, real_time=scenario.real_time,
        outputs_where=scenario.where("outputs"), loops=LoopOptions(**scenario.loops),
        info={"title": scenario.title, "scenario": str(scenario.path) if scenario.path else None},
    )
    return system, settings
