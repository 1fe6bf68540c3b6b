"""Drive FMUs through fmpy's low-level API, the way an importer does (test helper)."""

from __future__ import annotations

import ctypes
from collections.abc import Callable

import numpy as np
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Model, FMU2Slave, fmi2CallbackFunctions, fmi2CallbackLoggerTYPE
from fmpy.fmi3 import FMU3Model, FMU3Slave
from scipy.integrate import solve_ivp


class Driven:
    """An instantiated FMU with name-based get/set."""

    def __init__(self, path, kind: str, start_values: dict[str, float] | None = None, tolerance: float | None = None,
                 log: list | None = None):
        """Instantiate and initialize; with ``log`` a list, FMU messages are appended as (status, text)."""
        self.md = read_model_description(str(path))
        self.fmi3 = self.md.fmiVersion.startswith("3")
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        self.types = {v.name: v.type for v in self.md.modelVariables}
        self.unzipdir = extract(str(path))
        ident = (self.md.coSimulation if kind == "cs" else self.md.modelExchange).modelIdentifier
        cls = {("cs", False): FMU2Slave, ("me", False): FMU2Model, ("cs", True): FMU3Slave, ("me", True): FMU3Model}[kind, self.fmi3]
        self.fmu = cls(guid=self.md.guid, unzipDirectory=self.unzipdir, modelIdentifier=ident, instanceName="t")
        self.kind = kind
        t0 = float(self.md.defaultExperiment.startTime or 0.0)
        if log is None:
            self.fmu.instantiate(loggingOn=True)
        elif self.fmi3:
            self.fmu.instantiate(loggingOn=True, logMessage=lambda env, status, cat, msg: log.append((status, msg.decode())))
        else:  # our own callbacks, without fmpy's printf proxy: the message must arrive whole
            self._callbacks = fmi2CallbackFunctions()
            self._callbacks.logger = fmi2CallbackLoggerTYPE(lambda env, name, status, cat, msg: log.append((status, msg.decode())))
            self.fmu.instantiate(callbacks=self._callbacks, loggingOn=True)
        for name, value in (start_values or {}).items():
            self.set(name, value)
        if self.fmi3:
            self.fmu.enterInitializationMode(tolerance=tolerance, startTime=t0)
            self.fmu.exitInitializationMode()
            if kind == "me":
                self.fmu.enterContinuousTimeMode()
        else:
            self.fmu.setupExperiment(tolerance=tolerance, startTime=t0)
            self.fmu.enterInitializationMode()
            self.fmu.exitInitializationMode()
            if kind == "me":
                self.fmu.enterContinuousTimeMode()
        self.nx = len(self.md.derivatives)

    def get(self, names: list[str]) -> np.ndarray:
        vrs = [self.vr[n] for n in names]
        return np.array(self.fmu.getFloat64(vrs) if self.fmi3 else self.fmu.getReal(vrs))

    def set(self, name: str, value: float) -> None:
        """Set through the setter of the variable's type (the FMU refuses another)."""
        kind = self.types[name]
        if kind == "Boolean":
            self.fmu.setBoolean([self.vr[name]], [bool(value)])
        elif kind in ("Integer", "Int32", "Enumeration"):
            (self.fmu.setInt32 if self.fmi3 else self.fmu.setInteger)([self.vr[name]], [int(value)])
        else:
            (self.fmu.setFloat64 if self.fmi3 else self.fmu.setReal)([self.vr[name]], [value])

    def free(self) -> None:
        self.fmu.terminate()
        self.fmu.freeInstance()


def simulate_cs(path, t_end: float, h: float, outputs: list[str], inputs: Callable[[float], dict] | None = None,
                start_values=None, tolerance=1e-10) -> tuple[np.ndarray, np.ndarray]:
    """Co-Simulation: inputs held over each step (their value at the step's start)."""
    d = Driven(path, "cs", start_values, tolerance)
    n = int(round(t_end / h))
    times, rows = [0.0], [d.get(outputs)]
    for k in range(n):
        t = k * h
        for name, value in (inputs(t) if inputs else {}).items():
            d.set(name, value)
        d.fmu.doStep(t, h)
        times.append((k + 1) * h)
        rows.append(d.get(outputs))
    d.free()
    return np.array(times), np.array(rows)


def simulate_me(path, t_end: float, outputs: list[str], inputs: Callable[[float], dict] | None = None,
                start_values=None, rtol=1e-11, t_eval=None) -> tuple[np.ndarray, np.ndarray]:
    """Model Exchange driven by scipy's DOP853 at a tight tolerance; inputs set at every evaluation."""
    d = Driven(path, "me", start_values)
    nx = d.nx
    xbuf = (ctypes.c_double * max(nx, 1))()
    dbuf = (ctypes.c_double * max(nx, 1))()
    d.fmu.getContinuousStates(xbuf, nx)
    x0 = np.array(xbuf[:nx])

    def rhs(t, x):
        d.fmu.setTime(t)
        xbuf[:nx] = list(x)
        d.fmu.setContinuousStates(xbuf, nx)
        for name, value in (inputs(t) if inputs else {}).items():
            d.set(name, value)
        (d.fmu.getContinuousStateDerivatives if d.fmi3 else d.fmu.getDerivatives)(dbuf, nx)
        return np.array(dbuf[:nx])

    t_eval = np.linspace(0, t_end, 201) if t_eval is None else t_eval
    sol = solve_ivp(rhs, (0, t_end), x0, method="DOP853", rtol=rtol, atol=rtol * 1e-2, t_eval=t_eval)
    assert sol.success, sol.message
    rows = []
    for t, x in zip(sol.t, sol.y.T):
        rhs(t, x)
        rows.append(d.get(outputs))
    d.free()
    return sol.t, np.array(rows)
