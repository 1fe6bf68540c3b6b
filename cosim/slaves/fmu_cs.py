"""An FMU in Co-Simulation: the FMU integrates itself over each step.

Termination: an FMI 2 FMU that returns ``fmi2Discard`` and then reports
``fmi2GetBooleanStatus(fmi2Terminated)`` asked to stop; an FMI 3 FMU sets
``terminateSimulation``. Either ends the slave at the FMU's last successful time (its
``fmi2LastSuccessfulTime`` or ``lastSuccessfulTime``): :meth:`do_step` returns False and
:attr:`stopped_at` holds that time. A Discard without termination is an error.

FMI 3 early return: an FMU that can return early (``canReturnEarlyAfterIntermediateUpdate``) and
handle a variable communication step is instantiated with ``earlyReturnAllowed``; one that
cannot is not (the master's steps are constant, so it never sees a variable step); when it returns early (at an event inside the step) the slave completes
the communication step with further ``fmi3DoStep`` calls from the time it stopped at, so the
master's grid is unchanged.
"""

from __future__ import annotations

import ctypes
import logging

from cosim.slaves.fmu import STATUS, FmuSlave

__all__ = ["CoSimulationSlave"]

log = logging.getLogger(__name__)

#: early returns allowed in one communication step before the slave gives up
MAX_EARLY_RETURNS = 10000


class CoSimulationSlave(FmuSlave):
    """FMI 2.0 / 3.0 Co-Simulation FMU (see :class:`~cosim.slaves.fmu.FmuSlave` for parameters).

    Inputs are constant over a communication step (zero-order hold), so coupling through a
    Co-Simulation FMU is first order in the step size.
    """

    interface = "cs"

    def setup(self, start_ns: int, stop_ns: int, seed: int) -> None:
        from fmpy.fmi2 import FMU2Slave
        from fmpy.fmi3 import FMU3Slave

        self._time = start_ns / 1e9
        self.stopped_at = None
        cs = self.md.coSimulation
        self._early_return = bool(cs.canHandleVariableCommunicationStepSize and cs.canReturnEarlyAfterIntermediateUpdate)
        if self.fmi_version == 2:
            self._instantiate(FMU2Slave, "cs")
            self._call("setupExperiment", self.tolerance, start_ns / 1e9, stop_ns / 1e9)
        else:
            self._instantiate(FMU3Slave, "cs", earlyReturnAllowed=self._early_return)
        self._apply_start_values()
        self._start, self._stop = start_ns / 1e9, stop_ns / 1e9
        dll = self.fmu.dll
        if self.fmi_version == 2:
            self._do_step_fn = dll.fmi2DoStep
            self._set_derivatives = dll.fmi2SetRealInputDerivatives if self.max_input_derivative_order() else None
        else:
            self._do_step_fn = dll.fmi3DoStep
            self._flags = [ctypes.c_bool(), ctypes.c_bool(), ctypes.c_bool(), ctypes.c_double()]
            self._flag_refs = [ctypes.byref(f) for f in self._flags]

    def initialize(self) -> None:
        self._enter_and_exit_initialization(self.tolerance)

    def _stop_at(self, t: float) -> bool:
        self.stopped_at = self._time = t
        log.info("%s asked to terminate at t = %.9g s", self.name, t)
        return False

    def do_step(self, t_ns: int, dt_ns: int) -> bool:
        t, h = t_ns / 1e9, dt_ns / 1e9
        self._time = t
        if self.stopped_at is not None:
            return False
        if self.fmi_version == 2:
            return self._after_step2(t, self._do_step_fn(self._c, t, h, 1))
        status = self._do_step_fn(self._c, t, h, True, *self._flag_refs)
        f = self._flags
        return self._after_step3(t, t + h, status, f[1].value, f[2].value, f[3].value)

    def _after_step2(self, t: float, status: int) -> bool:
        """Status of fmi2DoStep from ``t``: fine, a termination (Discard + fmi2Terminated) or an error."""
        if status == 2:  # fmi2Discard: the FMU may have asked to terminate
            from fmpy.fmi2 import fmi2LastSuccessfulTime, fmi2Terminated

            if self._call("getBooleanStatus", fmi2Terminated):
                try:
                    last = self._call("getRealStatus", fmi2LastSuccessfulTime)
                except Exception:  # optional in FMI 2; the step's start is then the best we know
                    last = t
                return self._stop_at(last)
        if status > 1:
            raise self._error(f"fmi2DoStep returned fmi2{STATUS[status]}", "fmi2DoStep", status)
        return True

    def _after_step3(self, t: float, t_end: float, status: int, terminate: bool, early: bool, last: float) -> bool:
        """Outcome of fmi3DoStep from ``t``; an early return is completed with further steps to ``t_end``."""
        for _ in range(MAX_EARLY_RETURNS):
            if status > 1:
                raise self._error(f"fmi3DoStep returned fmi3{STATUS[status]}", "fmi3DoStep", status)
            if terminate:
                return self._stop_at(last)
            if not early or last >= t_end:
                return True
            if last <= t:
                raise self._error(f"fmi3DoStep returned early at t = {last:.17g} without progress", "fmi3DoStep", status)
            t = self._time = last
            status = self._do_step_fn(self._c, t, t_end - t, True, *self._flag_refs)
            f = self._flags
            terminate, early, last = f[1].value, f[2].value, f[3].value
        raise self._error(f"more than {MAX_EARLY_RETURNS} early returns in one step", "fmi3DoStep")

    # --- input derivatives (FMI 2 canInterpolateInputs) -------------------------------------
    def max_input_derivative_order(self) -> int:
        # FMI 2 bounds no order; the FMU refuses an order it cannot use, with its own message
        return 2**31 - 1 if self.fmi_version == 2 and self.md.coSimulation.canInterpolateInputs else 0

    def input_derivatives_refused(self) -> str:
        if self.fmi_version == 3:
            return "FMI 3 has no function to set input derivatives (fmi2SetRealInputDerivatives has no FMI 3 successor)"
        return "its model description does not declare canInterpolateInputs"

    def derivative_handle(self, names, orders):
        n = len(names)
        vr = (ctypes.c_uint * n)(*[self._sv[x].valueReference for x in names])
        order = (ctypes.c_int * n)(*orders)
        return vr, order, (ctypes.c_double * n)(), n

    def set_input_derivatives(self, handle, values) -> None:
        vr, order, buf, n = handle
        buf[:] = values
        status = self._set_derivatives(self._c, vr, n, order, buf)
        if status > 1:
            raise self._error(f"fmi2SetRealInputDerivatives returned {STATUS[status]}", "setRealInputDerivatives", status)

    # --- the compiled inner loop ------------------------------------------------------------
    def native_kind(self) -> int | None:
        from cosim import native

        return native.K_FMU2 if self.fmi_version == 2 else native.K_FMU3

    def native_entry(self, in_handle, out_handle):
        from cosim import native

        if any(h is not None and h[0] == "slow" for h in (in_handle, out_handle)):
            return None
        addr = lambda f: ctypes.cast(f, ctypes.c_void_p).value  # noqa: E731
        e = native.Entry()
        e.kind = self.native_kind()
        e.c = self._c if isinstance(self._c, int) else self._c.value
        e.set, e.get, e.step = addr(self._set_real), addr(self._get_real), addr(self._do_step_fn)
        if self.fmi_version == 2 and self._set_derivatives is not None:
            e.set_der = addr(self._set_derivatives)
        e.vr_in = ctypes.addressof(in_handle[0]) if in_handle is not None else None
        e.vr_out = ctypes.addressof(out_handle[0]) if out_handle is not None else None
        return e

    def native_resume(self, entry, t_ns: int, dt_ns: int) -> tuple[bool, str]:
        from cosim import native

        t, h = t_ns / 1e9, dt_ns / 1e9
        self._time = t
        if entry.at == native.AT_SET:
            raise self._error(f"fmi{self.fmi_version}Set{'Real' if self.fmi_version == 2 else 'Float64'} returned "
                              f"{STATUS[entry.status]}", "setReal", entry.status)
        if entry.at == native.AT_SET_DER:
            raise self._error(f"fmi2SetRealInputDerivatives returned {STATUS[entry.status]}", "setRealInputDerivatives",
                              entry.status)
        if entry.at == native.AT_GET:
            raise self._error(f"fmi{self.fmi_version}Get{'Real' if self.fmi_version == 2 else 'Float64'} returned "
                              f"{STATUS[entry.status]}", "getReal", entry.status)
        if self.fmi_version == 2:
            return self._after_step2(t, entry.status), "next"
        return self._after_step3(t, t + h, entry.status, entry.flags[1], entry.flags[2], entry.last), "next"
