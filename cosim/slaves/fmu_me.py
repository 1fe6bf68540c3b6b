"""An FMU in Model Exchange, integrated by the master, with FMI events.

The master owns the integration and therefore sees inputs *inside* its steps. For each
connected continuous input the algorithm chooses (see :meth:`cosim.system.System.interpolation_mode`):

``interpolate``
    the source stepped before this slave, so the value set before the step belongs to the
    end of the step: :math:`u(t) = u_k + (u_{k+1} - u_k)(t - t_k)/h`;
``extrapolate``
    the source steps after this slave (a loop), so the value belongs to the start:
    :math:`u(t) = u_k + (u_k - u_{k-1})(t - t_k)/h_{k-1}` (hold on the first step);
``hold``
    discrete inputs (a controller's zero-order hold) and inputs set by events;
``slope``, ``hermite``
    a derivative connection gives the input's rate (order 1): where the value belongs to the
    step's start, :math:`u(t) = u_k + u'_k (t - t_k)`; where it belongs to the end (an
    interpolated input), the cubic through :math:`u_k, u'_k, u_{k+1}, u'_{k+1}` (Hermite),
    fourth order in the step where linear interpolation is second. An input ``u`` whose
    companion input ``der(u)`` (its ``derivative`` attribute) is connected too takes the
    companion's values as its rates, and ``der(u)`` follows the cubic's derivative.

With either linear rule the coupling error is second order in the step (first order with
hold, as in Co-Simulation).

Integrators (:mod:`cosim.slaves.integrators`): CVode by default, which keeps its history across
communication steps, except where a held input changed (a jump of the right-hand side: CVode
restarts there, see :meth:`ModelExchangeSlave._input_polynomial`); or a scipy method restarted
at every communication step and after every event.

Or ``DOPRI5``: Dormand–Prince 5(4) in the compiled inner loop (:mod:`cosim.native`), keeping its
step size across communication steps and stepping in C unless an event needs Python.

Events, as FMI 2 and 3 define them: time events end an integration segment at
``nextEventTime``; state events are located on the event indicators (CVode's root finding,
:func:`~cosim.slaves.integrators.locate_event` for scipy, and the same bisection on the
Dormand–Prince dense output in C for DOPRI5); step events come from ``completedIntegratorStep``,
called after every accepted integrator step when the FMU needs it (CVode then runs in one-step
mode; DOPRI5 calls it in C), whose ``enterEventMode`` makes an event at that step and whose
``terminateSimulation`` stops there. Each
event is handled by the event iteration (``newDiscreteStates``/``updateDiscreteStates`` until no
new discrete states are needed), after which the states are read back and the integrator
restarts. ``terminateSimulation`` stops the slave at the event time: :meth:`do_step` returns
False and :attr:`stopped_at` holds that time; the FMU then holds its post-event values (which
the recorder writes at the end of the communication step).
"""

from __future__ import annotations

import ctypes
import logging
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from cosim.errors import ScenarioError
from cosim.slaves.fmu import STATUS, FmuSlave
from cosim.slaves.integrators import SCIPY_METHODS, CVodeIntegrator, IntegratorError, ScipyIntegrator

__all__ = ["ModelExchangeSlave"]

log = logging.getLogger(__name__)

_METHODS = ("CVode", "DOPRI5", *SCIPY_METHODS)
_MODES = {"hold": 0, "interpolate": 1, "extrapolate": 2, "slope": 3, "hermite": 4}  # cosim.native HOLD, ..., HERMITE
#: events allowed inside one communication step before the slave gives up (a Zeno model)
MAX_EVENTS_PER_STEP = 10000


class ModelExchangeSlave(FmuSlave):
    """FMI 2.0 / 3.0 Model Exchange FMU.

    Parameters
    ----------
    name, path, start_values, tolerance, debug_logging
        As for :class:`~cosim.slaves.fmu.FmuSlave`.
    solver : mapping, optional
        ``method`` (default ``"CVode"``; ``"DOPRI5"``, Dormand–Prince 5(4) in the compiled inner
        loop keeping its step size across communication steps and restarting it after events;
        or one of the scipy methods LSODA, RK45, RK23, DOP853, Radau, BDF),
        ``rtol`` (default: ``tolerance``, else the FMU's default experiment tolerance, else
        1e-6), ``atol`` (default ``rtol * 1e-3``), ``max_step`` (s, default unlimited).
    """

    interface = "me"
    interpolates_inputs = True

    def __init__(self, name: str, path, *, solver: Mapping[str, Any] | None = None, **kwargs: Any) -> None:
        super().__init__(name, path, **kwargs)
        opts = dict(solver or {})
        unknown = set(opts) - {"method", "rtol", "atol", "max_step"}
        if unknown:
            raise ScenarioError(f"slave {name!r}: unknown solver option(s) {', '.join(sorted(unknown))}; "
                                "valid: method, rtol, atol, max_step")
        self.method = opts.get("method", "CVode")
        if self.method not in _METHODS:
            raise ScenarioError(f"slave {name!r}: solver method {self.method!r} is not one of {', '.join(_METHODS)}")
        de = self.default_experiment() or {}
        self.rtol = float(opts.get("rtol", self.tolerance or de.get("tolerance", 1e-6)))
        self.atol = float(opts.get("atol", self.rtol * 1e-3))
        self.max_step = float(opts.get("max_step", np.inf))
        self._inputs = [n for n, v in self.variables.items() if v.causality == "input" and v.type == "Real"]
        self._input_index = {n: i for i, n in enumerate(self._inputs)}
        self._mode = ["hold"] * len(self._inputs)
        # the inputs' rates (slope mode), shared with the slave's own DOPRI5 entry
        self._slope_c = (ctypes.c_double * max(len(self._inputs), 1))()
        self._slope = np.ctypeslib.as_array(self._slope_c)[: len(self._inputs)]
        self._slope_before = np.zeros(len(self._inputs))   # the rates of the previous communication point
        # an input u whose rate is another input, der(u) (its ``derivative`` attribute), by index
        svs = {v.name: v for v in self.md.modelVariables}
        self._companion = {self._input_index[v.derivative.name]: self._input_index[n] for n, v in svs.items()
                           if n in self._input_index and v.derivative is not None and v.derivative.name in self._input_index}
        self._connected: set[int] = set()   # inputs a value connection drives
        self._rate_from: dict[int, int] = {}   # inputs ramped with their companion's values (_resolve_modes)
        self.nx = len(self.md.derivatives)
        self.nz = int(self.md.numberOfEventIndicators or 0)
        me = self.md.modelExchange
        self._needs_completed_step = bool(me is not None and me.needsCompletedIntegratorStep)
        if self.method == "DOPRI5":
            from cosim import native

            if native.load() is None:
                raise ScenarioError(f"slave {name!r}: DOPRI5 runs in the compiled inner loop, which cannot be built "
                                    "here (gcc missing or COSIM_NATIVE=0); use CVode")
        self._py_rhs = 0
        self.events = 0
        self.restarts = 0
        self.input_jumps = 0       # communication points where a held input jumped (CVode restarts)
        self.completed_steps = 0   # completedIntegratorStep calls
        self.step_events = 0       # of which asked for an event
        self._integrator = None

    @property
    def function_evaluations(self) -> int:
        """Right-hand sides evaluated so far, in Python callbacks and in the compiled loop."""
        entries = [getattr(self, k, None) for k in ("_cv_entry", "_dopri")]
        return self._py_rhs + sum(e.rhs for e in entries if e is not None)

    # --- input derivatives: the slope mode --------------------------------------------------
    def max_input_derivative_order(self) -> int:
        return 1

    def derivative_handle(self, names, orders):
        idx = np.array([self._input_index[n] for n in names], dtype=np.intp)
        for i in idx:  # the rate, not the values' difference, ramps the input inside each step
            self._mode[i] = "hermite" if self._mode[i] == "interpolate" else "slope"
            self._rate_from.pop(int(i), None)
        self._by_mode = None
        return idx

    def _resolve_modes(self) -> None:
        """Ramp an input ``u`` whose companion ``der(u)`` is connected too with the companion's
        values as its rates, as the FMU's own Co-Simulation does (a derivative connection of ``u``
        comes first). Where ``u`` is a Hermite cubic, ``der(u)`` without a rate of its own follows
        the cubic's derivative, so the two agree inside the step. Once the connections are known."""
        for i, j in self._companion.items():
            if i in self._rate_from or self._mode[i] in ("slope", "hermite") or not {i, j} <= self._connected:
                continue
            self._mode[i] = "hermite" if self._mode[i] == "interpolate" else "slope"
            self._rate_from[i] = j

    def set_input_derivatives(self, handle, values) -> None:
        self._slope_before[handle] = self._slope[handle]
        self._slope[handle] = values

    def native_derivatives(self, handle, names):
        """The kernel's side of :meth:`derivative_handle` for an entry with inputs ``names``: each
        derivative's position among them (the kernel writes the rate there, then ramps with it)."""
        at = (ctypes.c_uint * len(handle))(*[list(names).index(self._inputs[i]) for i in handle])
        return at, (ctypes.c_int * len(handle))(*([1] * len(handle))), None, len(handle)

    def set_input_interpolation(self, name: str, mode: str) -> None:
        if name in self._input_index:
            i = self._input_index[name]
            self._mode[i] = mode
            self._connected.add(i)
            self._rate_from.pop(i, None)
            self._by_mode = None

    # --- life cycle -------------------------------------------------------------------------
    def setup(self, start_ns: int, stop_ns: int, seed: int) -> None:
        from fmpy.fmi2 import FMU2Model
        from fmpy.fmi3 import FMU3Model

        self._time = start_ns / 1e9
        self._start, self._stop = start_ns / 1e9, stop_ns / 1e9
        self._instantiate(FMU2Model if self.fmi_version == 2 else FMU3Model, "me")
        if self.fmi_version == 2:
            self._call("setupExperiment", self.rtol, self._start, self._stop)
        self._apply_start_values()
        n = max(self.nx, 1)
        self._x_c = (ctypes.c_double * n)()
        self._x = np.ctypeslib.as_array(self._x_c)[: self.nx]
        # the model functions once more, with raw pointers for the integrators' callbacks
        dll, v, vp, sz = self.fmu.dll, self.fmi_version, ctypes.c_void_p, ctypes.c_size_t
        st = ctypes.c_int

        def raw(name2: str, name3: str, *args):
            return ctypes.CFUNCTYPE(st, vp, *args)((name2 if v == 2 else name3, dll))

        self._set_time = raw("fmi2SetTime", "fmi3SetTime", ctypes.c_double)
        self._set_states = raw("fmi2SetContinuousStates", "fmi3SetContinuousStates", vp, sz)
        self._get_states = raw("fmi2GetContinuousStates", "fmi3GetContinuousStates", vp, sz)
        self._get_der = raw("fmi2GetDerivatives", "fmi3GetContinuousStateDerivatives", vp, sz)
        self._get_ind = raw("fmi2GetEventIndicators", "fmi3GetEventIndicators", vp, sz)
        self._u_latest = np.array([float(self.variables[n].start or 0.0) for n in self._inputs])
        self._u_before = self._u_latest.copy()
        self._h_in = super().real_handle(self._inputs) if self._inputs else None
        self._h_ramp = None
        self._ramp_handles: dict[tuple, Any] = {}   # by the set of ramped inputs
        self._by_mode: dict[str, list[int]] | None = None   # input indices per interpolation mode
        self._dt_prev: float | None = None
        self._next_event: float | None = None
        self._terminated = False
        self._restart = False
        self.stopped_at = None

    def initialize(self) -> None:
        self._enter_and_exit_initialization(self.rtol)
        if self._event_iteration():
            self._terminated = True
            self.stopped_at = self._start
            log.info("%s asked to terminate in its initial event iteration", self.name)
            return
        self._call("enterContinuousTimeMode")
        self._read_states()
        if self.method == "DOPRI5":
            self._dopri = None  # made at the first step, when the inputs hold their start-time values
            self._events_in_step = (None, 0)  # (t_ns of the communication step, events in it)
            return
        self._integrator = self._make_integrator(self._start, self._x.copy())
        self._integrator.reset(self._start, self._x.copy())
        self._step_request: str | None = None
        if self._needs_completed_step:
            self._integrator.on_step = self._completed_step

    def _make_integrator(self, t0: float, x0: np.ndarray):
        if self.method == "CVode":
            from cosim import native

            lib, self._cv_entry = native.load(), None
            if lib is not None:  # right-hand sides and indicators in C, the step's inputs from Python
                self._cv_entry = self._kernel_entry(self._inputs, None)
                n = max(len(self._inputs), 1)   # the entry's input polynomials, which Python fills each step
                self._cv_a, self._cv_b, self._cv_c2, self._cv_c3 = (
                    np.ctypeslib.as_array((ctypes.c_double * n).from_address(getattr(self._cv_entry, k)))
                    for k in ("a", "b", "c2", "c3"))
                c_fns = (ctypes.cast(lib.kernel_rhs, ctypes.c_void_p).value, ctypes.cast(lib.kernel_roots, ctypes.c_void_p).value,
                         ctypes.addressof(self._cv_entry))
            return CVodeIntegrator(self._rhs, self._indicators, self.nx, self.nz, t0, x0, rtol=self.rtol,
                                   atol=self.atol, max_step=self.max_step, native=c_fns if lib is not None else None)
        return ScipyIntegrator(self.method, self._rhs, self._indicators, self.nx, self.nz, rtol=self.rtol,
                               atol=self.atol, max_step=self.max_step)

    def terminate(self) -> None:
        if self._integrator is not None and hasattr(self._integrator, "close"):
            self._integrator.close()
        self._integrator = None
        super().terminate()

    def _event_iteration(self) -> bool:
        """Update discrete states until converged; returns True when the FMU asks to terminate."""
        update = "newDiscreteStates" if self.fmi_version == 2 else "updateDiscreteStates"
        for _ in range(1000):
            need, terminate, _, _, defined, t_next = self._call(update)
            if terminate:
                return True
            if not need:
                break
        else:
            raise self._error("event iteration did not converge in 1000 iterations (newDiscreteStatesNeeded stays true)")
        self._next_event = float(t_next) if defined else None
        return False

    def _read_states(self) -> None:
        if self.nx:
            self._check(self._get_states(self._c, self._x_c, self.nx), "GetContinuousStates")

    def _check(self, status: int, function: str) -> None:
        if status > 1:
            raise self._error(f"fmi{self.fmi_version}{function} returned {STATUS[status]}", function, status)

    # --- values -----------------------------------------------------------------------------
    def real_handle(self, names: Sequence[str]) -> Any:
        h = super().real_handle(names)
        if names and all(n in self._input_index for n in names):
            return ("inputs", np.array([self._input_index[n] for n in names], dtype=np.intp), h)
        return h

    def set_reals(self, handle: Any, values: Sequence[float]) -> None:
        if handle[0] == "inputs":
            _, idx, h = handle
            self._u_before[idx] = self._u_latest[idx]
            self._u_latest[idx] = values
            super().set_reals(h, values)
            return
        super().set_reals(handle, values)

    def get_reals(self, handle: Any) -> Sequence[float]:
        if handle[0] == "inputs":
            return super().get_reals(handle[2])
        return super().get_reals(handle)

    def set(self, name: str, value: Any) -> None:
        var = self.variables.get(name)
        if self._initialized and var is not None and var.causality == "input" and name not in self._input_index:
            self._set_discrete_input(name, value)  # Integer, Boolean, Enumeration, String: discrete (FMI)
            return
        super().set(name, value)
        i = self._input_index.get(name)
        if i is not None and self._initialized:
            jump = self._u_latest[i] != float(value)
            self._u_latest[i] = self._u_before[i] = float(value)
            self._restart |= bool(jump and self._integrator is not None)   # an event's jump: as a held input's
        elif self._integrator is not None:
            # a tunable parameter changes the right-hand side: restart the integrator there
            self._restart = True
        elif getattr(self, "_dopri", None) is not None:
            self._dopri.fresh = 1

    def _set_discrete_input(self, name: str, value: Any) -> None:
        """A discrete input changes at an event only (FMI 2.0.4 §3.2.3, FMI 3 §3.2.3: set in event
        mode, then the event iteration): a new value is an event at the current time."""
        if self._terminated or self.get(name) == value:
            return
        self._call("enterEventMode")
        super().set(name, value)
        self.events += 1
        if self._event_iteration():
            self._terminated_at(self._time)
            return
        self._call("enterContinuousTimeMode")
        self._read_states()
        if self._integrator is not None:
            self._restart = True
        elif getattr(self, "_dopri", None) is not None:
            self._dopri.fresh = 1

    # --- integration ------------------------------------------------------------------------
    def _input_polynomial(self, t0: float, dt: float) -> bool:
        """Coefficients u(t) = a + s (b + s (c + s d)), s = t - t0, for the inputs of this step (c and
        d only for Hermite inputs); returns True when a held input changed at ``t0``.

        A held input's change is a jump of the right-hand side, across which CVode's history
        (order, step size, error estimates) is invalid: CVode restarts there instead of failing
        error tests down to tiny steps (measured on PitchAxis, whose motor voltage is a
        controller's zero-order hold: faster, and closer to a tight reference). Called every
        communication step, so the index sets of the modes and the handles of the ramped inputs
        are computed once, and the few inputs are handled as Python floats.
        """
        if self._by_mode is None:
            self._resolve_modes()
            self._by_mode = {m: [i for i, x in enumerate(self._mode) if x == m] for m in _MODES}
        latest, before = self._u_latest.tolist(), self._u_before.tolist()   # a few inputs: plain floats are quicker
        held, ii, ee = self._by_mode["hold"], self._by_mode["interpolate"], self._by_mode["extrapolate"]
        slope, hermite = self._by_mode["slope"], self._by_mode["hermite"]
        jumped = any(latest[i] != before[i] for i in held)
        self.input_jumps += jumped
        a, b = list(latest), [0.0] * len(latest)
        for i in ii:
            a[i] = before[i]
            b[i] = (latest[i] - before[i]) / dt
        if self._dt_prev:
            for i in ee:
                b[i] = (latest[i] - before[i]) / self._dt_prev
        c, d = [0.0] * len(latest), [0.0] * len(latest)
        if slope or hermite:  # the rates: of derivative connections, or a companion der(u)'s values
            rate, rate_before = self._slope.tolist(), self._slope_before.tolist()
            for i, j in self._rate_from.items():
                rate[i], rate_before[i] = latest[j], before[j]
            for i in slope:
                b[i] = rate[i]
            for i in hermite:  # the operations of kernel.c's me_step, in its order
                m0, m1 = rate_before[i], rate[i]
                du = (latest[i] - before[i]) / dt
                a[i], b[i] = before[i], m0
                c[i] = (3.0 * du - 2.0 * m0 - m1) / dt
                d[i] = (m0 + m1 - 2.0 * du) / (dt * dt)
            for i in hermite:  # der(u), with no rate of its own, as the cubic's derivative
                j = self._rate_from.get(i)
                if j is not None and self._mode[j] not in ("slope", "hermite"):
                    a[j], b[j], c[j], d[j] = b[i], 2.0 * c[i], 3.0 * d[i], 0.0
        self._ua, self._ub, self._uc, self._ud, self._t0 = a, b, c, d, t0
        if getattr(self, "_cv_entry", None) is not None:  # CVode's C callbacks set the inputs themselves
            n = len(a)
            self._cv_a[:n], self._cv_b[:n], self._cv_c2[:n], self._cv_c3[:n] = a, b, c, d
            self._cv_entry.t0 = t0
        ramped = (tuple(i for i in range(len(b)) if b[i] != 0.0 or c[i] != 0.0 or d[i] != 0.0) if hermite
                  else tuple(i for i, slope_i in enumerate(b) if slope_i != 0.0))
        self._ramped = ramped
        if ramped not in self._ramp_handles:
            self._ramp_handles[ramped] = super().real_handle([self._inputs[i] for i in ramped]) if ramped else None
        self._h_ramp = self._ramp_handles[ramped]
        if self._h_ramp is not None:
            super().set_reals(self._h_in, a)
        return jumped

    def _set_inputs_at(self, t: float) -> None:
        if self._h_ramp is not None:
            a, b, c, d, s = self._ua, self._ub, self._uc, self._ud, t - self._t0
            super().set_reals(self._h_ramp, [a[i] + s * (b[i] + s * (c[i] + s * d[i])) for i in self._ramped])

    def _rhs(self, t: float, x: int, dx: int) -> None:
        c = self._c
        self._py_rhs += 1
        if self._set_time(c, t) > 1 or self._set_states(c, x, self.nx) > 1:
            raise self._error(f"setting time and states at t = {t:.9g} failed", "SetContinuousStates")
        if self._h_ramp is not None:
            self._set_inputs_at(t)
        self._check(self._get_der(c, dx, self.nx), "GetDerivatives")

    def _indicators(self, t: float, x: int, z: int) -> None:
        c = self._c
        if self._set_time(c, t) > 1 or (self.nx and self._set_states(c, x, self.nx) > 1):
            raise self._error(f"setting time and states at t = {t:.9g} failed", "SetContinuousStates")
        if self._h_ramp is not None:
            self._set_inputs_at(t)
        self._check(self._get_ind(c, z, self.nz), "GetEventIndicators")

    def _load(self, t: float, x: np.ndarray) -> None:
        """Leave the FMU at (t, x) with the inputs of t (the callbacks leave it anywhere)."""
        self._check(self._set_time(self._c, t), "SetTime")
        if self.nx:
            self._x[:] = x
            self._check(self._set_states(self._c, self._x_c, self.nx), "SetContinuousStates")
        self._set_inputs_at(t)

    def _event(self, t: float, x: np.ndarray) -> bool:
        """Handle an event at (t, x); returns True when the FMU asks to terminate."""
        self._load(t, x)
        if self._event_here(t):
            return True
        self._integrator.reset(t, self._x.copy())
        return False

    def _event_here(self, t: float) -> bool:
        """The event iteration at ``t`` with the FMU already there; the new states in ``_x``.
        Returns True when the FMU asks to terminate."""
        self.events += 1
        self._time = t
        self._call("enterEventMode")
        if self._event_iteration():
            return True
        self._call("enterContinuousTimeMode")
        self._read_states()
        return False

    def _completed_step(self, t: float, x: np.ndarray) -> bool:
        """``completedIntegratorStep`` after an integrator step at (t, x); True to stop there for
        the event or the termination it asks for (``self._step_request``)."""
        self._load(t, x)
        self.completed_steps += 1
        enter, terminate = self._call("completedIntegratorStep")
        if terminate:
            self._step_request = "terminate"
        elif enter:
            self.step_events += 1
            self._step_request = "event"
        return self._step_request is not None

    def statistics(self) -> dict[str, Any]:
        """Events, CVode restarts after a failure, held-input jumps (where CVode restarts too) and
        ``completedIntegratorStep`` calls (and the step events among them)."""
        dopri = getattr(self, "_dopri", None)  # with DOPRI5 the kernel makes the calls, one per accepted step
        completed = dopri.accepted if dopri is not None and self._needs_completed_step else self.completed_steps
        return {"events": self.events, "restarts": self.restarts, "input_jumps": self.input_jumps,
                "completed_steps": completed, "step_events": self.step_events}

    def _terminated_at(self, t: float) -> bool:
        self._terminated = True
        self.stopped_at = t
        self._time = t
        log.info("%s asked to terminate at t = %.9g s", self.name, t)
        return False

    def _integrate(self, t0: float, t1: float, x: np.ndarray) -> tuple[float | None, Any]:
        """Integrate from ``t0`` to ``t1`` through the events on the way.

        Returns ``(t1, x)``, or ``(None, t)`` when the FMU asked to terminate at ``t``.
        """
        eps = 1e-12 * max(1.0, abs(t1))
        integ, t = self._integrator, t0
        for _ in range(MAX_EVENTS_PER_STEP):
            te = self._next_event
            time_event_due = te is not None and te <= t1 + eps
            t_stop = max(te, t) if time_event_due else t1
            stopped = False
            if t_stop > t:
                t, x, stopped = integ.advance(t_stop)
            request, self._step_request = self._step_request, None
            if request == "terminate":
                return None, t
            time_event = time_event_due and t >= t_stop - eps
            if time_event:
                t = max(t, te)
            if stopped or time_event:   # a state event or a step event (or both) at t
                if self._event(t, x):
                    return None, t
                x = self._x.copy()
            if t >= t1 - eps:
                return t1, x
        raise self._chattering(t0)

    def _chattering(self, t0: float):
        """The error for more than MAX_EVENTS_PER_STEP events in the step from ``t0`` (a Zeno model)."""
        return self._error(f"more than {MAX_EVENTS_PER_STEP} events in one step from t = {t0:.9g} s "
                           "(a model chattering at an event?)")

    # --- DOPRI5: Dormand-Prince in the compiled inner loop --------------------------------
    def _kernel_entry(self, names: Sequence[str], out_handle: Any, prev_values: np.ndarray | None = None,
                      prev_rates: np.ndarray | None = None):
        """A kernel entry for this FMU with the inputs ``names``: DOPRI5 steps it (states shared by
        all its entries), CVode calls its right-hand side and indicators (``kernel_rhs``, ``kernel_roots``).

        ``prev_values``, ``prev_rates``: the inputs and their rates of the previous communication
        point (default: the latest set)."""
        from cosim import native

        dll, v = self.fmu.dll, self.fmi_version
        addr = lambda f: ctypes.cast(f, ctypes.c_void_p).value  # noqa: E731
        n, nx = len(names), max(self.nx, 1)
        if not hasattr(self, "_dp_x"):  # the states, work space and indicators, kept across steps
            self._dp_x = (ctypes.c_double * nx)(*self._x)
            self._dp_work = (ctypes.c_double * (12 * nx))()
            self._dp_ind = (ctypes.c_double * max(2 * self.nz, 1))()
        self._resolve_modes()
        idx = [self._input_index[x] for x in names]
        vr = (ctypes.c_uint * max(n, 1))(*[self._sv[x].valueReference for x in names])
        mode = (ctypes.c_int32 * max(n, 1))(*[_MODES[self._mode[i]] for i in idx])
        prev_values = self._u_latest if prev_values is None else prev_values
        prev = (ctypes.c_double * max(n, 1))(*[prev_values[i] for i in idx])
        a, b = (ctypes.c_double * max(n, 1))(), (ctypes.c_double * max(n, 1))()
        c2, c3 = (ctypes.c_double * max(n, 1))(), (ctypes.c_double * max(n, 1))()
        prev_rates = self._slope if prev_rates is None else prev_rates
        prev_rate = (ctypes.c_double * max(n, 1))(*[prev_values[self._rate_from[i]] if i in self._rate_from
                                                    else prev_rates[i] for i in idx])
        # the position among names of the companion whose value is each input's rate, or -1
        rate_from = (ctypes.c_int32 * max(n, 1))(*[idx.index(self._rate_from[i]) if i in self._rate_from else -1
                                                   for i in idx])
        e = native.Entry(kind=native.K_ME2 if v == 2 else native.K_ME3, c=self._c, n_in=n, nx=self.nx)
        e.set, e.get = addr(self._set_real), addr(self._get_real)
        e.set_time = addr(dll.fmi2SetTime if v == 2 else dll.fmi3SetTime)
        e.set_states = addr(dll.fmi2SetContinuousStates if v == 2 else dll.fmi3SetContinuousStates)
        e.get_der = addr(dll.fmi2GetDerivatives if v == 2 else dll.fmi3GetContinuousStateDerivatives)
        e.get_ind, e.nz = addr(dll.fmi2GetEventIndicators if v == 2 else dll.fmi3GetEventIndicators), self.nz
        e.x, e.work, e.ind = map(ctypes.addressof, (self._dp_x, self._dp_work, self._dp_ind))
        if self._needs_completed_step:
            e.completed = addr(dll.fmi2CompletedIntegratorStep if v == 2 else dll.fmi3CompletedIntegratorStep)
        e.t_event = self._next_event if self._next_event is not None else np.inf
        e.fresh = 1
        e.vr_in, e.mode, e.prev, e.a, e.b = map(ctypes.addressof, (vr, mode, prev, a, b))
        e.c2, e.c3, e.prev_rate, e.rate_from = map(ctypes.addressof, (c2, c3, prev_rate, rate_from))
        e.vr_out = ctypes.addressof(out_handle[0]) if out_handle is not None else None
        e.rtol, e.atol, e.max_step = self.rtol, self.atol, min(self.max_step, 1e300)
        self._dp_keep = getattr(self, "_dp_keep", []) + [vr, mode, prev, a, b, c2, c3, prev_rate, rate_from]
        if names is not self._inputs:  # in the kernel's group: the derivative connections' rates, gathered there
            rates = (ctypes.c_double * max(n, 1))()
            e.der_in = ctypes.addressof(rates)
            self._dp_keep.append(rates)
        else:  # the slave's own entry: the rates Python sets (slope mode), inputs from a private table
            e.der_in = ctypes.addressof(self._slope_c)
            self._dp_in = (ctypes.c_double * max(n, 1))()
            src = (ctypes.c_int64 * max(n, 1))(*range(n))
            gain = (ctypes.c_double * max(n, 1))(*([1.0] * n))
            off, buf = (ctypes.c_double * max(n, 1))(), (ctypes.c_double * max(n, 1))()
            e.src, e.gain, e.offset, e.input = map(ctypes.addressof, (src, gain, off, buf))
            self._dp_keep += [src, gain, off, buf]
        return e

    def native_kind(self) -> int | None:
        from cosim import native

        if self.method != "DOPRI5":
            return None
        return native.K_ME2 if self.fmi_version == 2 else native.K_ME3

    def native_entry(self, in_handle, out_handle):
        if out_handle is not None and out_handle[0] == "slow":
            return None
        names = [self._inputs[i] for i in in_handle[1]] if in_handle is not None else []
        return self._kernel_entry(names, out_handle)

    def native_attach(self, entry, dt_ns: int) -> None:
        self._dopri = entry  # stepped by the kernel's group from now on (do_step is not called)

    def native_resume(self, entry, t_ns: int, dt_ns: int) -> tuple[bool, str]:
        from cosim import native

        if entry.at == native.AT_EVENT:
            return self._kernel_event(entry, t_ns)
        self._time = t_ns / 1e9
        what = "DOPRI5 step size underflow" if entry.status == 3 and entry.at == 2 else f"status {STATUS[entry.status]}"
        raise self._error(f"integration failed ({what})", "DOPRI5", entry.status)

    def _kernel_event(self, entry, t_ns: int) -> tuple[bool, str]:
        """The event the kernel stopped at (``entry.t_cur``, the FMU there; ``entry.event`` says
        which kinds): the event iteration, then the kernel goes on with the new states and
        ``nextEventTime``, its indicators and first step size computed afresh."""
        from cosim import native

        t = entry.t_cur
        step, count = self._events_in_step
        count = count + 1 if step == t_ns else 1
        if count > MAX_EVENTS_PER_STEP:
            raise self._chattering(t_ns / 1e9)
        self._events_in_step = (t_ns, count)
        self.step_events += bool(entry.event & native.EV_STEP)
        if entry.event & native.EV_TERMINATE or self._event_here(t):
            return self._terminated_at(t), "next"
        if self.nx:
            ctypes.memmove(self._dp_x, self._x_c, 8 * self.nx)
        entry.t_event = self._next_event if self._next_event is not None else np.inf
        entry.fresh = 1
        return True, "again"

    def _dopri_step(self, t_ns: int, dt_ns: int) -> bool:
        from cosim import native

        if self._dopri is None:  # this step's inputs are set already: the previous ones are in _u_before
            self._dopri = self._kernel_entry(self._inputs, None, self._u_before, self._slope_before)
        e, step = self._dopri, native.load().kernel_step
        self._dp_in[: len(self._inputs)] = self._u_latest.tolist()
        # t and h exactly as the algorithm passes them to the kernel (t1 - t0 would round differently)
        while step(ctypes.addressof(e), 1, 0, ctypes.addressof(self._dp_in), t_ns / 1e9, dt_ns / 1e9) >= 0:
            ok, resume = self.native_resume(e, t_ns, dt_ns)
            if resume == "next":  # terminated at an event
                return ok
        self._time = (t_ns + dt_ns) / 1e9
        return True

    def do_step(self, t_ns: int, dt_ns: int) -> bool:
        if self._terminated:
            return False
        if self.method == "DOPRI5":
            return self._dopri_step(t_ns, dt_ns)
        t0, t1 = t_ns / 1e9, (t_ns + dt_ns) / 1e9
        self._time = t0
        self._next_event_at_start = self._next_event
        jumped = self._input_polynomial(t0, t1 - t0)
        integ = self._integrator
        self._read_states()
        if self._restart or (jumped and self.method == "CVode"):
            integ.reset(t0, self._x.copy())
            self._restart = False
        x0, events = self._x.copy(), self.events
        try:
            t, x = self._integrate(t0, t1, x0)
        except IntegratorError as exc:
            if self.method != "CVode" or self.events != events:  # an event changed the model: no redo
                raise self._error(str(exc)) from None
            # CVode's history across an input's kink at t0 can defeat its error test (a stiff
            # region reached with a stale Jacobian and a high order): start afresh from t0
            self.restarts += 1
            log.debug("%s: %s; CVode restarted at t = %.9g s", self.name, exc, t0)
            self._next_event, self._step_request = self._next_event_at_start, None
            integ.reset(t0, x0)
            try:
                t, x = self._integrate(t0, t1, x0)
            except IntegratorError as exc2:
                raise self._error(f"{exc2} (also after restarting CVode at t = {t0:.9g} s)") from None
        if t is None:
            return self._terminated_at(x)
        self._load(t1, x)
        self._time = t1
        self._dt_prev = t1 - t0
        return True
