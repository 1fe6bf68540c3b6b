"""An FMU in Co-Simulation: the FMU integrates itself; inputs are held over each step."""

from __future__ import annotations

import ctypes
import logging

from cosim.slaves.fmu import STATUS, FmuSlave

__all__ = ["CoSimulationSlave"]

log = logging.getLogger(__name__)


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
        self._instantiate(FMU2Slave if self.fmi_version == 2 else FMU3Slave, "cs")
        if self.fmi_version == 2:
            self._call("setupExperiment", self.tolerance, start_ns / 1e9, stop_ns / 1e9)
        self._apply_start_values()
        self._start, self._stop = start_ns / 1e9, stop_ns / 1e9
        dll = self.fmu.dll
        if self.fmi_version == 2:
            self._do_step_fn = dll.fmi2DoStep
        else:
            self._do_step_fn = dll.fmi3DoStep
            self._flags = [ctypes.c_bool(), ctypes.c_bool(), ctypes.c_bool(), ctypes.c_double()]
            self._flag_refs = [ctypes.byref(f) for f in self._flags]

    def initialize(self) -> None:
        self._enter_and_exit_initialization(self.tolerance)

    def do_step(self, t_ns: int, dt_ns: int) -> bool:
        t = t_ns / 1e9
        self._time = t
        if self.fmi_version == 2:
            status = self._do_step_fn(self._c, t, dt_ns / 1e9, 1)
            if status > 1:
                raise self._error(f"fmi2DoStep returned fmi2{STATUS[status]}", "fmi2DoStep", status)
            return True
        status = self._do_step_fn(self._c, t, dt_ns / 1e9, True, *self._flag_refs)
        if status > 1:
            raise self._error(f"fmi3DoStep returned fmi3{STATUS[status]}", "fmi3DoStep", status)
        event, terminate, early = self._flags[0].value, self._flags[1].value, self._flags[2].value
        if early:
            raise self._error(f"fmi3DoStep returned early at t = {self._flags[3].value}", "fmi3DoStep", status)
        if event:
            # eventModeUsed is False, so the FMU handles its events inside doStep
            log.debug("%s: event handled inside fmi3DoStep at %s", self.name, t)
        return not terminate
