"""An FMU in Model Exchange, integrated by the master with an error-controlled solver.

The master owns the integration (scipy ``solve_ivp``: LSODA, RK45, DOP853, Radau, BDF) and
therefore sees inputs *inside* its steps. For each connected continuous input the
algorithm chooses (see :meth:`cosim.system.System.interpolation_mode`):

``interpolate``
    the source stepped before this slave, so the value set before the step belongs to the
    end of the step: :math:`u(t) = u_k + (u_{k+1} - u_k)(t - t_k)/h`;
``extrapolate``
    the source steps after this slave (a loop), so the value belongs to the start:
    :math:`u(t) = u_k + (u_k - u_{k-1})(t - t_k)/h_{k-1}` (hold on the first step);
``hold``
    discrete inputs (a controller's zero-order hold) and inputs set by events.

With either linear rule the coupling error is second order in the step (first order with
hold, as in Co-Simulation). The solver is restarted at each communication point (the input
polynomial changes there) but keeps its last step size, so it does not start from scratch.
Time events (``nextEventTime``) end integration segments; state events are located with
the FMU's event indicators as ``solve_ivp`` terminal events; ``completedIntegratorStep`` is
called once per communication step.
"""

from __future__ import annotations

import ctypes
import logging
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from cosim.errors import ScenarioError
from cosim.slaves.fmu import STATUS, FmuSlave

__all__ = ["ModelExchangeSlave"]

log = logging.getLogger(__name__)

_METHODS = ("LSODA", "RK45", "RK23", "DOP853", "Radau", "BDF")


class ModelExchangeSlave(FmuSlave):
    """FMI 2.0 / 3.0 Model Exchange FMU.

    Parameters
    ----------
    name, path, start_values, tolerance, debug_logging
        As for :class:`~cosim.slaves.fmu.FmuSlave`.
    solver : mapping, optional
        ``method`` (default ``"LSODA"``), ``rtol`` (default: ``tolerance``, else the FMU's
        default experiment tolerance, else 1e-6), ``atol`` (default ``rtol * 1e-3``),
        ``max_step`` (s, default unlimited).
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
        self.method = opts.get("method", "LSODA")
        if self.method not in _METHODS:
            raise ScenarioError(f"slave {name!r}: solver method {self.method!r} is not one of {', '.join(_METHODS)}")
        de = self.default_experiment() or {}
        self.rtol = float(opts.get("rtol", self.tolerance or de.get("tolerance", 1e-6)))
        self.atol = float(opts.get("atol", self.rtol * 1e-3))
        self.max_step = float(opts.get("max_step", np.inf))
        self._inputs = [n for n, v in self.variables.items() if v.causality == "input" and v.type == "Real"]
        self._input_index = {n: i for i, n in enumerate(self._inputs)}
        self._mode = ["hold"] * len(self._inputs)
        self.nx = len(self.md.derivatives)
        self.nz = int(self.md.numberOfEventIndicators or 0)
        self.function_evaluations = 0

    def set_input_interpolation(self, name: str, mode: str) -> None:
        if name in self._input_index:
            self._mode[self._input_index[name]] = mode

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
        self._dx_c = (ctypes.c_double * n)()
        self._z_c = (ctypes.c_double * max(self.nz, 1))()
        self._x = np.ctypeslib.as_array(self._x_c)[: self.nx]
        self._dx = np.ctypeslib.as_array(self._dx_c)[: self.nx]
        self._z = np.ctypeslib.as_array(self._z_c)[: self.nz]
        dll = self.fmu.dll
        v = self.fmi_version
        self._set_time = dll.fmi2SetTime if v == 2 else dll.fmi3SetTime
        self._set_states = dll.fmi2SetContinuousStates if v == 2 else dll.fmi3SetContinuousStates
        self._get_states = dll.fmi2GetContinuousStates if v == 2 else dll.fmi3GetContinuousStates
        self._get_der = dll.fmi2GetDerivatives if v == 2 else dll.fmi3GetContinuousStateDerivatives
        self._get_ind = dll.fmi2GetEventIndicators if v == 2 else dll.fmi3GetEventIndicators
        ni = len(self._inputs)
        self._u_latest = np.array([float(self.variables[n].start or 0.0) for n in self._inputs])
        self._u_before = self._u_latest.copy()
        self._h_in = super().real_handle(self._inputs) if ni else None
        self._first_step: float | None = None
        self._dt_prev: float | None = None
        self._next_event: float | None = None

    def initialize(self) -> None:
        self._enter_and_exit_initialization(self.rtol)
        self._event_iteration()
        self._check(self._get_states(self._c, self._x_c, self.nx), "GetContinuousStates")
        self._state = self._x.copy()
        self._t = self._start

    def _event_iteration(self) -> None:
        """Event mode → update discrete states until converged → continuous-time mode."""
        for _ in range(1000):
            if self.fmi_version == 2:
                need, terminate, _, _, defined, t_next = self._call("newDiscreteStates")
            else:
                need, terminate, _, _, defined, t_next = self._call("updateDiscreteStates")
            if terminate:
                self._terminate_requested = True
            if not need:
                break
        else:
            raise self._error("event iteration did not converge in 1000 iterations")
        self._next_event = t_next if defined else None
        self._call("enterContinuousTimeMode")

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
        super().set(name, value)
        i = self._input_index.get(name)
        if i is not None and self._initialized:
            self._u_latest[i] = self._u_before[i] = float(value)

    # --- integration ------------------------------------------------------------------------
    def _input_polynomial(self, t0: float, dt: float) -> None:
        """Coefficients u(t) = a + b (t - t0) for the inputs of this step."""
        a = self._u_latest.copy()
        b = np.zeros_like(a)
        for i, mode in enumerate(self._mode):
            if mode == "interpolate":
                a[i] = self._u_before[i]
                b[i] = (self._u_latest[i] - self._u_before[i]) / dt
            elif mode == "extrapolate" and self._dt_prev:
                b[i] = (self._u_latest[i] - self._u_before[i]) / self._dt_prev
        self._ua, self._ub, self._t0 = a, b, t0
        self._ramped = np.flatnonzero(b != 0.0) if len(b) else np.zeros(0, dtype=np.intp)
        if len(self._ramped):
            self._h_ramp = super().real_handle([self._inputs[i] for i in self._ramped])
        else:
            self._h_ramp = None
        if self._h_in is not None:
            super().set_reals(self._h_in, list(a))

    def _set_inputs_at(self, t: float) -> None:
        if self._h_ramp is not None:
            r = self._ramped
            super().set_reals(self._h_ramp, list(self._ua[r] + self._ub[r] * (t - self._t0)))

    def _load(self, t: float, x: np.ndarray) -> None:
        self._check(self._set_time(self._c, t), "SetTime")
        self._x[:] = x
        self._check(self._set_states(self._c, self._x_c, self.nx), "SetContinuousStates")
        self._set_inputs_at(t)

    def _rhs(self, t: float, x: np.ndarray) -> np.ndarray:
        self._load(t, x)
        self.function_evaluations += 1
        self._check(self._get_der(self._c, self._dx_c, self.nx), "GetDerivatives")
        return self._dx.copy()

    def _indicator(self, i: int):
        def f(t: float, x: np.ndarray) -> float:
            self._load(t, x)
            self._check(self._get_ind(self._c, self._z_c, self.nz), "GetEventIndicators")
            return float(self._z[i])

        f.terminal = True
        return f

    def do_step(self, t_ns: int, dt_ns: int) -> bool:
        from scipy.integrate import solve_ivp

        t0, t1 = t_ns / 1e9, (t_ns + dt_ns) / 1e9
        dt = t1 - t0
        self._time = t0
        self._input_polynomial(t0, dt)
        t, x = t0, self._state
        events = [self._indicator(i) for i in range(self.nz)] if self.nz else None
        self._terminate_requested = False
        for _ in range(10000):
            if t >= t1:
                break
            t_end = t1
            if self._next_event is not None and t < self._next_event < t1:
                t_end = self._next_event
            if self.nx:
                first = min(self._first_step, t_end - t) if self._first_step else None
                sol = solve_ivp(self._rhs, (t, t_end), x, method=self.method, rtol=self.rtol, atol=self.atol,
                                first_step=first, max_step=self.max_step, events=events)
                if sol.status == -1:
                    raise self._error(f"{self.method} failed at t = {sol.t[-1]:.9g}: {sol.message}")
                if len(sol.t) > 2:
                    self._first_step = float(max(np.diff(sol.t[-3:])))
                elif len(sol.t) == 2 and self._first_step is None:
                    self._first_step = float(sol.t[1] - sol.t[0])
                t, x = float(sol.t[-1]), sol.y[:, -1].copy()
                state_event = sol.status == 1
            else:
                t, state_event = t_end, False
            time_event = self._next_event is not None and t >= self._next_event
            if state_event or time_event:
                self._time = t
                self._load(t, x)
                self._call("enterEventMode")
                self._event_iteration()
                self._check(self._get_states(self._c, self._x_c, self.nx), "GetContinuousStates")
                x = self._x.copy()
        else:
            raise self._error(f"more than 10000 events in one step from t = {t0}")
        self._load(t1, x)
        self._state = x
        self._time = t1
        enter, terminate = self._call("completedIntegratorStep")
        if enter:
            self._call("enterEventMode")
            self._event_iteration()
            self._check(self._get_states(self._c, self._x_c, self.nx), "GetContinuousStates")
            self._state = self._x.copy()
        self._dt_prev = dt
        return not (terminate or self._terminate_requested)
