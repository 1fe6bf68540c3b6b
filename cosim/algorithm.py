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

Published Real values live in one table ``V`` (a ctypes double array). Consecutive slaves
that step every base step and need no Python inside a step (Co-Simulation FMUs, noise
sources, blocks with a compiled step; see :meth:`cosim.slaves.base.Slave.native_entry`) run as
one call of the compiled inner loop (:mod:`cosim.native`); the others step in Python. Both
read and write ``V`` the same way, so the results do not depend on which runs where. When
every slave stepped in Python has a multiple ``m > 1``, the base steps on which none of them
is due run as one kernel call for many steps (:meth:`FixedStepAlgorithm.advance`).
"""

from __future__ import annotations

import ctypes
import time
from dataclasses import dataclass, field
from typing import Any

from cosim import native
from cosim.errors import SlaveError
from cosim.loops import LoopOptions, LoopSolver
from cosim.slaves.base import Slave
from cosim.slaves.python_block import BlockSlave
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
    in_names: list[str] = field(default_factory=list)   # the Real inputs of in_handle
    plan: list[tuple[int, float, float]] = field(default_factory=list)   # (V index, gain, offset)
    der_handle: Any = None   # the input derivatives that derivative connections set
    der_plan: list[tuple[int, float, float]] = field(default_factory=list)   # as plan, for der_handle
    slow: list[tuple] = field(default_factory=list)   # (source, name, target name, converter, connection)
    out_handle: Any = None
    out_names: list[str] = field(default_factory=list)
    out_off: int = 0
    busy_ns: int = 0
    steps: int = 0
    native: Any = None     # the kernel's Entry when this slave runs in the compiled loop
    keep: tuple = ()       # arrays the kernel's Entry points into


class FixedStepAlgorithm:
    """Step a :class:`System` with base step ``system.step_ns``.

    Parameters
    ----------
    system : System
    use_native : bool, optional
        Run eligible slaves in the compiled inner loop (default: when it can be built).

    Attributes
    ----------
    stop_requested : str or None
        Name of a slave that asked to stop (the execution ends after this base step).
    steps_done : int
        Base steps completed by :meth:`advance` (also when a slave failed inside it).
    """

    #: How algebraic loops are solved (the execution sets the scenario's)
    loop_options = LoopOptions()

    def __init__(self, system: System, use_native: bool | None = None) -> None:
        self.system = system
        self.h = system.step_ns
        self.stop_requested: str | None = None
        self.steps_done = 0
        self.entries: list[_Entry] = []
        self._lib = native.load() if use_native in (None, True) else None

    def prepare(self) -> None:
        """Build transfer plans, handles and the value table; call after the slaves are set up."""
        sysm = self.system
        for i, name in enumerate(sysm.order):
            s = sysm.by_name[name]
            m = sysm.multiples[name]
            self.entries.append(_Entry(i, s, m, m * self.h, at_end=bool(sysm.feedthrough_inputs(s))))
        # outputs each slave publishes: its Real outputs used by connections
        used: dict[str, list[str]] = {e.slave.name: [] for e in self.entries}
        for c in sysm.connections:
            if self._fast(c) and c.source_variable not in used[c.source_slave]:
                used[c.source_slave].append(c.source_variable)
        by_target: dict[str, list] = {e.slave.name: [] for e in self.entries}
        for c in sysm.connections:
            by_target[c.target_slave].append(c)
        in_loop = {n for members, _ in sysm.loops for n in members}
        native_ok = {e.slave.name: self._lib is not None and e.m == 1 and e.slave.native_kind() is not None
                     and e.slave.name not in in_loop and all(self._fast(c) for c in by_target[e.slave.name])
                     for e in self.entries}
        size = 0
        for e in self.entries:
            if native_ok[e.slave.name] and e.slave.native_kind() in (native.K_NOISE, native.K_BLOCK):
                used[e.slave.name] = e.slave.names("output")  # all of them: the kernel publishes the block's outputs
            e.out_names = used[e.slave.name]
            e.out_handle = e.slave.real_handle(e.out_names) if e.out_names else None
            e.out_off, size = size, size + len(e.out_names)
        self.V = (ctypes.c_double * max(size, 1))()
        self._V_addr = ctypes.addressof(self.V)
        pos = {e.slave.name: e for e in self.entries}
        for e in self.entries:
            reals, ders = [], []
            for c in by_target[e.slave.name]:
                src = pos[c.source_slave]
                if c.derivative:  # Real to Real (cosim.system): the value table's fast path
                    ders.append((c.target_variable, c.derivative))
                    e.der_plan.append((src.out_off + src.out_names.index(c.source_variable), float(c.gain), float(c.offset)))
                    continue
                if self._fast(c):
                    reals.append(c.target_variable)
                    e.plan.append((src.out_off + src.out_names.index(c.source_variable), float(c.gain), float(c.offset)))
                else:
                    e.slow.append((src.slave, c.source_variable, c.target_variable, sysm.converters[c.target], c))
                if e.slave.interpolates_inputs:
                    e.slave.set_input_interpolation(c.target_variable, sysm.interpolation_mode(c))
            e.in_handle = e.slave.real_handle(reals) if reals else None
            e.in_names = reals
            if ders:
                e.der_handle = e.slave.derivative_handle(*zip(*ders))
        self._native_ok = native_ok
        self.loops_by_first = {members[0]: [pos[n] for n in members] for members, _ in sysm.loops}
        self.loop_solvers = {members[0]: LoopSolver(self, self.loops_by_first[members[0]], labels, self.loop_options)
                             for members, labels in sysm.loops}

    def _fast(self, c) -> bool:
        """A connection between Real variables (the value table's fast path)."""
        sysm = self.system
        return sysm.variable(c.source)[1].type == "Real" and sysm.variable(c.target)[1].type == "Real"

    def _transfer_slow(self, e: _Entry) -> None:
        """Connections of other types, value by value, converted (cosim.conversion)."""
        for src, sname, dname, convert, c in e.slow:
            value = src.get(sname)
            if convert is not None:
                try:
                    value = convert(value)
                except ValueError as exc:
                    where = f" ({c.where})" if c.where else ""
                    raise SlaveError(e.slave.name, f"connection {c.source} -> {c.target}{where}: {exc}") from None
            e.slave.set(dname, value)

    def _build_runs(self) -> None:
        """Group consecutive native slaves into kernel calls (after initialization).

        All native slaves share one array of kernel entries, in order; each group is a slice
        of it, and :meth:`advance` steps the whole array when no other slave is due.
        """
        runs: list[tuple[str, Any]] = []
        group: list[_Entry] = []
        native_entries: list[_Entry] = []
        loop_of = {members[0]: (members, labels) for members, labels in self.system.loops}
        skip: set[str] = set()
        for e in self.entries + [None]:
            if e is not None and e.slave.name in skip:
                continue
            if e is not None and self._native_ok[e.slave.name]:
                spec = e.slave.native_entry(e.in_handle, e.out_handle)
                if spec is not None:
                    self._fill_inputs(e, spec)
                    group.append(e)
                    continue
            if group:
                runs.append(("native", (len(native_entries), group)))
                native_entries += group
                group = []
            if e is not None and e.slave.name in loop_of:
                members, labels = loop_of[e.slave.name]
                skip.update(members)
                runs.append(("loop", (self.loops_by_first[e.slave.name], labels)))
            elif e is not None and isinstance(e.slave, BlockSlave) and e.m == 1 and not e.slow:
                runs.append(("block", self._block_stepper(e)))
            elif e is not None:
                runs.append(("python", e))
        arr = (native.Entry * max(len(native_entries), 1))(*[g.native for g in native_entries])
        size = ctypes.sizeof(native.Entry)
        for k, g in enumerate(native_entries):
            g.native = arr[k]  # the element inside the array the kernel writes
            g.slave.native_attach(g.native, g.dt_ns)
        self._native_arr = arr
        base = ctypes.addressof(arr)
        runs = [(kind, (base + size * run[0], run[1]) if kind == "native" else run) for kind, run in runs]
        self.runs = runs
        self._all_native = (base, native_entries)
        self._which = ctypes.c_int32(-1)  # kernel_steps: the entry that needs Python
        self._which_addr = ctypes.addressof(self._which)
        # the rates of the slaves stepped in Python, when none of them steps every base step
        others = [(kind, run) for kind, run in runs if kind != "native"]
        self._python_rates = ([(e.m, e.at_end) for _, e in others]
                              if all(kind == "python" and e.m > 1 for kind, e in others) else None)
        calls = {"native": self._native_stepper, "block": lambda run: (lambda k, t_ns: run(t_ns)),
                 "loop": lambda run: (lambda k, t_ns: self._step_loop(run, t_ns)),
                 "python": lambda e: (lambda k, t_ns: self._step_python(e, k, t_ns))}
        self._calls = [calls[kind](run) for kind, run in runs]

    @staticmethod
    def _fill_inputs(e: _Entry, spec) -> None:
        """The kernel's side of a slave's connections: sources in V, gains, offsets, output slot."""
        n = len(e.plan)
        src = (ctypes.c_int64 * max(n, 1))(*[i for i, _, _ in e.plan])
        gain = (ctypes.c_double * max(n, 1))(*[g for _, g, _ in e.plan])
        offset = (ctypes.c_double * max(n, 1))(*[o for _, _, o in e.plan])
        buf = (ctypes.c_double * max(n, 1))()
        spec.n_in, spec.src, spec.gain, spec.offset = n, *map(ctypes.addressof, (src, gain, offset))
        if not spec.input:  # else the slave's own input array (a compiled block's)
            spec.input = ctypes.addressof(buf)
        spec.n_out, spec.out = len(e.out_names), e.out_off
        e.native, e.keep = spec, (src, gain, offset, buf)
        if e.der_plan:  # derivative connections (FMI 2 Co-Simulation: set after the values; ME: the ramps' rates)
            vr, order, values, n = e.slave.native_derivatives(e.der_handle, e.in_names)
            der_src = (ctypes.c_int64 * n)(*[i for i, _, _ in e.der_plan])
            der_gain = (ctypes.c_double * n)(*[g for _, g, _ in e.der_plan])
            der_offset = (ctypes.c_double * n)(*[o for _, _, o in e.der_plan])
            spec.n_der = n
            spec.vr_der, spec.der_order = map(ctypes.addressof, (vr, order))
            if values is not None:  # else the slave's entry has its own
                spec.der_in = ctypes.addressof(values)
            spec.der_src, spec.der_gain, spec.der_offset = map(ctypes.addressof, (der_src, der_gain, der_offset))
            e.keep += (vr, order, der_src, der_gain, der_offset)

    def publish(self, e: _Entry) -> None:
        """Copy a slave's published outputs into the value table."""
        if e.out_handle is not None:
            self.V[e.out_off:e.out_off + len(e.out_names)] = list(e.slave.get_reals(e.out_handle))

    def publish_all(self) -> None:
        """Read every slave's published outputs (after initialization)."""
        for e in self.entries:
            self.publish(e)

    start_time = 0.0  #: seconds, for messages before the first step (set by the execution)

    def transfer_all(self) -> None:
        """Make inputs and outputs consistent at the start time, then set up the stepping.

        Gauss–Seidel sweeps (set inputs, re-read outputs) in order, repeated until the
        published values stop changing (at most one sweep per slave, which suffices for a
        system without algebraic loops).
        """
        V = self.V
        for _ in range(max(1, len(self.entries))):
            before = V[:]
            for e in self.entries:
                self._transfer(e)
                self.publish(e)
            if V[:] == before:
                break
        for solver in self.loop_solvers.values():
            solver.solve(self.start_time)
        self._build_runs()

    def _transfer(self, e: _Entry) -> None:
        """Set a slave's connected inputs (then their derivatives) from the value table."""
        V = self.V
        if e.plan:
            e.slave.set_reals(e.in_handle, [V[i] * g + o for i, g, o in e.plan])
        if e.der_plan:
            e.slave.set_input_derivatives(e.der_handle, [V[i] * g + o for i, g, o in e.der_plan])
        if e.slow:
            self._transfer_slow(e)

    def step(self, k: int, t_ns: int) -> None:
        """Perform base step ``k`` from ``t_ns`` to ``t_ns + h``."""
        for run in self._calls:
            run(k, t_ns)

    def advance(self, k: int, t_ns: int, count: int) -> int:
        """Perform base steps ``k .. k + count - 1`` from ``t_ns``, as :meth:`step` would one by one.

        The steps on which no Python slave is due run in one kernel call (no Python per step).

        Returns
        -------
        int
            Steps done: ``count``, or fewer when a slave asked to stop (:attr:`stop_requested`).
        """
        done, h = 0, self.h
        while done < count and self.stop_requested is None:
            kk, t = k + done, t_ns + done * h
            self.steps_done = kk
            free = self._free_steps(kk, count - done)
            if free:
                done += self._kernel_steps(t, free)
            else:
                self.step(kk, t)
                done += 1
        self.steps_done = k + done
        return done

    def _free_steps(self, k: int, limit: int) -> int:
        """How many of the next ``limit`` steps from ``k`` need no Python slave (0 without the kernel)."""
        rates = self._python_rates
        if rates is None or not self._all_native[1]:
            return 0
        for m, at_end in rates:
            limit = min(limit, (m - 1 - k) % m)  # publishing (and due, at_end) where (k + 1) % m == 0
            if not at_end:
                limit = min(limit, -k % m)  # due at the start of its interval, k % m == 0
        return limit

    def _kernel_steps(self, t_ns: int, count: int) -> int:
        """``count`` base steps of all native slaves in one call; returns the steps done (with a
        step the kernel handed back to Python, completed there)."""
        base, entries = self._all_native
        k = self._lib.kernel_steps(base, len(entries), self._V_addr, t_ns, self.h, count, self._which_addr)
        if k == count:
            return count
        self.steps_done += k
        self._resume_native((base, entries), self._which.value, t_ns + k * self.h)
        return k + 1

    def _step_python(self, e: _Entry, k: int, t_ns: int) -> None:
        V, h = self.V, self.h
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
            t0 = time.perf_counter_ns()
            slave = e.slave
            self._transfer(e)
            try:
                ok = slave.do_step(t_start, e.dt_ns)
            except SlaveError as exc:
                raise exc.with_time(t_start / 1e9)
            if not ok and self.stop_requested is None:
                self.stop_requested = slave.name
            if publish and e.out_handle is not None:
                V[e.out_off:e.out_off + len(e.out_names)] = e.slave.get_reals(e.out_handle)
            e.busy_ns += time.perf_counter_ns() - t0
            e.steps += 1
        elif publish and e.out_handle is not None:
            V[e.out_off:e.out_off + len(e.out_names)] = e.slave.get_reals(e.out_handle)

    def _block_stepper(self, e: _Entry):
        """A Python block stepping every base step, with its transfers inlined (the same
        operations as the generic path, fewer calls: blocks are most of the Python per step)."""
        block, V, perf = e.slave.block, self.V, time.perf_counter_ns
        values, step, dt = block.values, block.step, e.dt_ns / 1e9
        ins = [(name, i, g, o) for name, (i, g, o) in zip(e.in_handle or (), e.plan)]
        outs = [(e.out_off + j, name) for j, name in enumerate(e.out_names)]

        def run(t_ns: int) -> None:
            t0 = perf()
            for name, i, g, o in ins:
                values[name] = V[i] * g + o
            try:
                step(t_ns / 1e9, dt)
            except Exception as exc:  # as BlockSlave.do_step: a block's bug names the block and time
                raise e.slave.step_error(exc, t_ns) from exc
            for j, name in outs:
                V[j] = values[name]
            e.busy_ns += perf() - t0
            e.steps += 1

        return run

    def _native_stepper(self, run):
        """One base step of a kernel group: a single C call unless a slave needs Python."""
        addr, group = run
        n, step, V, h, resume = len(group), self._lib.kernel_step, self._V_addr, self.h / 1e9, self._resume_native

        def run_group(k: int, t_ns: int) -> None:
            j = step(addr, n, 0, V, t_ns / 1e9, h)
            if j >= 0:
                resume(run, j, t_ns)

        return run_group

    def _resume_native(self, run, j: int, t_ns: int) -> None:
        """Let slave ``j`` finish in Python what the kernel handed back, then let the kernel go on."""
        addr, group = run
        t, h, n = t_ns / 1e9, self.h / 1e9, len(group)
        while j >= 0:
            e = group[j]
            t0 = time.perf_counter_ns()
            try:
                ok, resume = e.slave.native_resume(e.native, t_ns, self.h)
            except SlaveError as exc:
                raise exc.with_time(t)
            if not ok and self.stop_requested is None:
                self.stop_requested = e.slave.name
            if resume == "next":
                self.publish(e)
                e.busy_ns += time.perf_counter_ns() - t0
                e.steps += 1
                j += 1
            else:  # "again": the slave refilled, the kernel redoes this entry
                e.busy_ns += time.perf_counter_ns() - t0
            j = self._lib.kernel_step(addr, n, j, self._V_addr, t, h) if j < n else -1

    def _step_loop(self, run, t_ns: int) -> None:
        """Step the slaves of an algebraic loop from consistent inputs, then solve the loop at the step's end."""
        entries, _ = run
        perf = time.perf_counter_ns
        for e in entries:
            t0 = perf()
            self._transfer(e)
            try:
                ok = e.slave.do_step(t_ns, e.dt_ns)
            except SlaveError as exc:
                raise exc.with_time(t_ns / 1e9)
            if not ok and self.stop_requested is None:
                self.stop_requested = e.slave.name
            e.busy_ns += perf() - t0
            e.steps += 1
        self.loop_solvers[entries[0].slave.name].solve((t_ns + self.h) / 1e9)

    def collect_timing(self) -> None:
        """Fold the kernel's per-slave counters into the entries (after the run)."""
        for e in self.entries:
            if e.native is not None:
                e.busy_ns += e.native.busy_ns
                e.steps += e.native.steps
                e.native.busy_ns = e.native.steps = 0
