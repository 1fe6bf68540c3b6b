"""A validated system: slaves, connections, rates and the Gauss–Seidel order.

Every check a caller's mistake can fail happens here, before any slave is instantiated:
unknown slaves or variables (with the nearest valid names), causality and type mismatches,
two connections into one input, rates that are not multiples of the communication step,
algebraic loops.
"""

from __future__ import annotations

import difflib
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

from cosim.connections import Connection, split_ref
from cosim.conversion import ConversionError, connection_converter
from cosim.errors import ScenarioError
from cosim.ordering import gauss_seidel_order
from cosim.slaves.base import Slave
from cosim.timebase import format_seconds
from cosim.variables import Variable

__all__ = ["System", "suggest"]


def suggest(name: str, candidates: Sequence[str], n: int = 3) -> str:
    """``"; did you mean 'a', 'b'?"`` for the nearest candidates (difflib), or ``""``."""
    close = difflib.get_close_matches(name, list(candidates), n=n, cutoff=0.5)
    if not close:
        # also try matching the last path component (phi vs inertia.phi)
        tail = name.rsplit(".", 1)[-1]
        close = [c for c in candidates if c.rsplit(".", 1)[-1] == tail][:n]
    return f"; did you mean {', '.join(repr(c) for c in close)}?" if close else ""


@dataclass
class System:
    """Slaves connected into one system.

    Parameters
    ----------
    slaves : sequence of Slave
        In declaration order (used to break ties in the ordering).
    connections : sequence of Connection
    step_ns : int
        Communication (base) step in nanoseconds.
    slave_steps_ns : mapping of str to int, optional
        Step of a slave; must be a whole multiple of ``step_ns`` (default: ``step_ns``).
    feedthrough : mapping of str to bool or list of str, optional
        Override a slave's direct feedthrough: False (no input feeds an output within a step),
        True (all do) or the list of inputs that do. Needed for FMUs whose model description
        gives no output ``dependencies`` (FMI then means: every output depends on every input).
    where : mapping of str to str, optional
        Location of each slave's declaration, for errors (``"file.toml:7"``).
    """

    slaves: Sequence[Slave]
    connections: Sequence[Connection]
    step_ns: int
    slave_steps_ns: Mapping[str, int] = field(default_factory=dict)
    feedthrough: Mapping[str, Any] = field(default_factory=dict)
    where: Mapping[str, str] = field(default_factory=dict)

    def __post_init__(self) -> None:
        self.by_name: dict[str, Slave] = {}
        for s in self.slaves:
            if s.name in self.by_name:
                raise ScenarioError(f"two slaves are named {s.name!r}", self.where.get(s.name))
            if "." in s.name or not s.name:
                raise ScenarioError(f"slave name {s.name!r} must be non-empty and contain no '.'", self.where.get(s.name))
            self.by_name[s.name] = s
        if self.step_ns <= 0:
            raise ScenarioError(f"the communication step must be positive, got {format_seconds(self.step_ns)}")
        self.multiples = self._check_rates()
        self._check_connections()
        self.order = self._order()
        self.position = {n: i for i, n in enumerate(self.order)}

    # --- checks -----------------------------------------------------------------------------
    def _check_rates(self) -> dict[str, int]:
        multiples = {}
        for s in self.slaves:
            step = self.slave_steps_ns.get(s.name, self.step_ns)
            if step <= 0 or step % self.step_ns:
                raise ScenarioError(
                    f"step {format_seconds(step)} of slave {s.name!r} is not a whole multiple of the "
                    f"communication step {format_seconds(self.step_ns)}; use a multiple such as "
                    f"{format_seconds(max(1, round(step / self.step_ns)) * self.step_ns)}",
                    self.where.get(s.name),
                )
            multiples[s.name] = step // self.step_ns
        return multiples

    def variable(self, ref: str, where: str | None = None, causality: str | None = None) -> tuple[Slave, Variable]:
        """Resolve ``"slave.var"``, raising :class:`ScenarioError` with suggestions."""
        sname, vname = split_ref(ref, where)
        slave = self.by_name.get(sname)
        if slave is None:
            raise ScenarioError(f"unknown slave {sname!r} in {ref!r}{suggest(sname, list(self.by_name))}", where)
        var = slave.variables.get(vname)
        if var is None:
            pool = [n for n, v in slave.variables.items() if causality is None or v.causality == causality] or list(slave.variables)
            what = f"{causality} " if causality else ""
            raise ScenarioError(f"slave {sname!r} has no {what}variable {vname!r}{suggest(vname, pool)}", where)
        return slave, var

    def _check_connections(self) -> None:
        seen: dict[str, Connection] = {}
        #: per target input: the conversion of each value (None: same type), see cosim.conversion
        self.converters: dict[str, Any] = {}
        for c in self.connections:
            src_slave, src = self.variable(c.source, c.where, "output")
            dst_slave, dst = self.variable(c.target, c.where, "input")
            if src.causality != "output":
                outs = src_slave.names("output")
                raise ScenarioError(
                    f"causality mismatch: {c.source!r} is {src.causality!r}, a connection must start at an output"
                    f"{suggest(src.name, outs)}", c.where)
            if dst.causality != "input":
                ins = dst_slave.names("input")
                raise ScenarioError(
                    f"causality mismatch: {c.target!r} is {dst.causality!r}, a connection must end at an input"
                    f"{suggest(dst.name, ins)}", c.where)
            try:
                convert = connection_converter(src.declared_type, dst.declared_type, dst.item_values)
            except ConversionError as exc:
                raise ScenarioError(f"type mismatch: {c.source!r} is {src.declared_type}, {c.target!r} is "
                                    f"{dst.declared_type}: {exc}", c.where) from None
            if (c.gain != 1.0 or c.offset != 0.0) and (src.type != "Real" or dst.type != "Real"):
                raise ScenarioError(f"gain/offset need Real variables; {c.source!r} is {src.declared_type}, "
                                    f"{c.target!r} is {dst.declared_type}", c.where)
            if c.interpolation not in (None, "linear", "hold"):
                raise ScenarioError(f"interpolation must be 'linear' or 'hold', got {c.interpolation!r}", c.where)
            if c.derivative:
                self._check_derivative(c, src, dst_slave, dst)
            else:
                self.converters[c.target] = convert
            key = (c.target, c.derivative)
            if key in seen:
                first = seen[key]
                at = f" (first at {first.where})" if first.where else ""
                what = f"derivative {c.derivative} of input" if c.derivative else "input"
                raise ScenarioError(f"{what} {c.target!r} is connected twice: from {first.source!r}{at} and from {c.source!r}", c.where)
            seen[key] = c
        #: the connection driving each input's value (derivative connections are not in it)
        self.driven = {target: c for (target, order), c in seen.items() if not order}

    @staticmethod
    def _check_derivative(c: Connection, src: Variable, dst_slave: Slave, dst: Variable) -> None:
        """A derivative connection joins Real variables and ends at a slave that takes input derivatives."""
        if src.type != "Real" or dst.type != "Real":
            raise ScenarioError(f"derivative connection {c.label}: derivatives need Real variables; {c.source!r} is "
                                f"{src.declared_type}, {c.target!r} is {dst.declared_type}", c.where)
        if c.interpolation is not None:
            raise ScenarioError(f"derivative connection {c.label}: 'interpolation' applies to values only", c.where)
        most = dst_slave.max_input_derivative_order()
        if c.derivative > most:
            why = dst_slave.input_derivatives_refused() if not most else f"it takes derivatives up to order {most}"
            raise ScenarioError(f"derivative connection {c.label}: slave {dst_slave.name!r} cannot take derivative "
                                f"{c.derivative} of its inputs: {why}", c.where)

    def feedthrough_inputs(self, slave: Slave) -> frozenset[str]:
        """Direct-feedthrough inputs of a slave after the scenario's override."""
        override = self.feedthrough.get(slave.name)
        if override is None:
            return slave.feedthrough_inputs()
        if isinstance(override, (list, tuple, set, frozenset)):
            bad = [n for n in override if n not in slave.names("input")]
            if bad:
                raise ScenarioError(f"direct_feedthrough of {slave.name!r} lists {bad[0]!r}, which is not an input"
                                    f"{suggest(bad[0], slave.names('input'))}", self.where.get(slave.name))
            return frozenset(override)
        return frozenset(slave.names("input")) if override else frozenset()

    def _order(self) -> list[str]:
        hard, soft = [], []
        for c in self.connections:
            a, b = c.source_slave, c.target_slave
            if c.target_variable in self.feedthrough_inputs(self.by_name[b]):
                label = f"{c.source} -> {c.target}" + (f" ({c.where})" if c.where else "")
                hard.append((a, b, label))
            else:
                soft.append((a, b))
        order, self.loops = gauss_seidel_order([s.name for s in self.slaves], hard, soft, self._solvable)
        return order

    def _solvable(self, members: list[str]) -> bool:
        """A loop the master can solve: every slave computes outputs from inputs and steps every base step."""
        for n in members:
            if not self.by_name[n].evaluates_outputs:
                return False
            if self.multiples[n] != 1:
                raise ScenarioError(f"slave {n!r} is in an algebraic loop and must step every communication step "
                                    f"(its step is {self.multiples[n]} steps)", self.where.get(n))
        return True

    def interpolation_mode(self, c: Connection) -> str:
        """``hold``, ``interpolate`` or ``extrapolate`` for the input of connection ``c``."""
        src_slave, src = self.variable(c.source)
        mode = c.interpolation or ("linear" if src.type == "Real" and src.variability == "continuous" else "hold")
        if mode == "hold":
            return "hold"
        a, b = c.source_slave, c.target_slave
        if self.position[a] < self.position[b] and self.multiples[a] == self.multiples[b]:
            return "interpolate"
        return "extrapolate"
