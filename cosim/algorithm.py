"""Fixed-step Gauss–Seidel stepping with per-slave rate multiples.

At base step ``k`` (from ``t_k`` to ``t_k + h``) the slaves are visited in the order of
:class:`cosim.system.System`. Before a slave steps, each of its connected inputs receives
``gain * output + offset`` of the value its source published last, so a slave ordered after
its source sees this step's value (Gauss–Seidel); otherwise it sees the previous one.

A slave with step multiple ``m > 1`` steps over ``m h``:

* without direct feedthrough (a plant) it steps at the *start* of its interval
  (``k % m == 0``), holding the inputs it has then;
* with direct feedthrough (a sampled controller) it steps at the *end* of its interval
  (``(k + 1) % m == 0``), reading inputs at ``t_k + h`` like a sampler;

and its outputs are published when its interval ends (``(k + 1) % m == 0``), so no slave
sees a value before its time. With ``m = 1`` both rules are plain Gauss–Seidel.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any

from cosim.errors import SlaveError
from cosim.slaves.base import Slave
from cosim.system import System

__all__ = ["FixedStepAlgorithm"]


@dataclass
class _Entry:
    index: int
    slave: Slave
    m: int
    dt_ns: int
    at_end: bool
    in_handle: Any = None
    plan: list[tuple[int, int, float, float]] = field(default_factory=list)
    slow: list[tuple[Slave, str, str]] = field(default_factory=list)
    out_handle: Any = None
    out_names: list[str] = field(default_factory=list)
    busy_ns: int = 0
    steps: int = 0


class FixedStepAlgorithm:
    """Step a :class:`System` with base step ``system.step_ns``.

    Attributes
    ----------
    stop_requested : str or None
        Name of a slave that asked to stop (the execution ends after this base step).
    """

    def __init__(self, system: System) -> None:
        self.system = system
        self.h = system.step_ns
        self.stop_requested: str | None = None
        self.entries: list[_Entry] = []

    def prepare(self) -> None:
        """Build transfer plans and handles; call after the slaves are set up."""
        sysm = self.system
        for i, name in enumerate(sysm.order):
            s = sysm.by_name[name]
            m = sysm.multiples[name]
            self.entries.append(_Entry(i, s, m, m * self.h, at_end=bool(sysm.feedthrough_inputs(s))))
        pos = sysm.position
        # outputs each slave publishes: its Real outputs used by connections
        used: dict[str, list[str]] = {e.slave.name: [] for e in self.entries}
        for c in sysm.connections:
            _, var = sysm.variable(c.source)
            if var.type == "Real" and c.source_variable not in used[c.source_slave]:
                used[c.source_slave].append(c.source_variable)
        for e in self.entries:
            e.out_names = used[e.slave.name]
            e.out_handle = e.slave.real_handle(e.out_names) if e.out_names else None
        by_target: dict[str, list] = {e.slave.name: [] for e in self.entries}
        for c in sysm.connections:
            by_target[c.target_slave].append(c)
        for e in self.entries:
            reals = []
            for c in by_target[e.slave.name]:
                src_entry = self.entries[pos[c.source_slave]]
                _, var = sysm.variable(c.source)
                if var.type == "Real":
                    reals.append(c.target_variable)
                    e.plan.append((src_entry.index, src_entry.out_names.index(c.source_variable), float(c.gain), float(c.offset)))
                else:
                    e.slow.append((src_entry.slave, c.source_variable, c.target_variable))
                if e.slave.interpolates_inputs:
                    e.slave.set_input_interpolation(c.target_variable, sysm.interpolation_mode(c))
            e.in_handle = e.slave.real_handle(reals) if reals else None
        self.buffers: list[Any] = [None] * len(self.entries)

    def publish_all(self) -> None:
        """Read every slave's published outputs (after initialization)."""
        for e in self.entries:
            if e.out_handle is not None:
                self.buffers[e.index] = list(e.slave.get_reals(e.out_handle))

    def transfer_all(self) -> None:
        """Make inputs and outputs consistent at the start time.

        Gauss–Seidel sweeps (set inputs, re-read outputs) in order, repeated until the
        published values stop changing (at most one sweep per slave, which suffices for a
        system without algebraic loops).
        """
        for _ in range(max(1, len(self.entries))):
            before = [None if b is None else list(b) for b in self.buffers]
            for e in self.entries:
                self._transfer(e)
                if e.out_handle is not None:
                    self.buffers[e.index] = list(e.slave.get_reals(e.out_handle))
            if self.buffers == before:
                break

    def _transfer(self, e: _Entry) -> None:
        if e.plan:
            bufs = self.buffers
            e.slave.set_reals(e.in_handle, [bufs[s][i] * g + o for s, i, g, o in e.plan])
        for src, sname, dname in e.slow:
            e.slave.set(dname, src.get(sname))

    def step(self, k: int, t_ns: int) -> None:
        """Perform base step ``k`` from ``t_ns`` to ``t_ns + h``."""
        h = self.h
        bufs = self.buffers
        perf = time.perf_counter_ns
        for e in self.entries:
            m = e.m
            if m == 1:
                due = publish = True
                t_start = t_ns
            else:
                publish = (k + 1) % m == 0
                if e.at_end:
                    due, t_start = publish, t_ns + h - e.dt_ns
                else:
                    due, t_start = k % m == 0, t_ns
            if due:
                t0 = perf()
                slave = e.slave
                if e.plan:
                    slave.set_reals(e.in_handle, [bufs[s][i] * g + o for s, i, g, o in e.plan])
                if e.slow:
                    for src, sname, dname in e.slow:
                        slave.set(dname, src.get(sname))
                try:
                    ok = slave.do_step(t_start, e.dt_ns)
                except SlaveError as exc:
                    raise exc.with_time(t_start / 1e9)
                if not ok and self.stop_requested is None:
                    self.stop_requested = slave.name
                if publish and e.out_handle is not None:
                    bufs[e.index] = slave.get_reals(e.out_handle)
                e.busy_ns += perf() - t0
                e.steps += 1
            elif publish and e.out_handle is not None:
                bufs[e.index] = e.slave.get_reals(e.out_handle)
