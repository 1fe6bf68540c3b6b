"""Exceptions of the co-simulation master.

A caller's mistake (bad scenario, unknown variable, wrong type) is a :class:`ScenarioError`
raised before any slave starts; a failure while running (an FMU returning an error, a
solver that does not converge) is a :class:`SlaveError` that names the slave, the time
and the slave's own message.
"""

from __future__ import annotations

from typing import Any

__all__ = ["CosimError", "ScenarioError", "SlaveError"]


class CosimError(Exception):
    """Base class of every error raised by :mod:`cosim`."""


class ScenarioError(CosimError, ValueError):
    """A scenario (file or Python description) that cannot be run.

    Parameters
    ----------
    message : str
        What is wrong and what would be valid.
    where : str, optional
        Location such as ``"pitch.toml:23"``; prefixed to the message.
    """

    def __init__(self, message: str, where: str | None = None) -> None:
        self.where = where
        self.reason = message
        super().__init__(f"{where}: {message}" if where else message)


class SlaveError(CosimError, RuntimeError):
    """A slave failed while the simulation was set up or running.

    Parameters
    ----------
    slave : str
        Name of the slave in the scenario.
    message : str
        What failed (e.g. ``"fmi2DoStep returned fmi2Error"``).
    time : float, optional
        Simulation time in seconds at which it failed.
    fmu_message : str, optional
        The last message the FMU logged before failing.
    function : str, optional
        The FMI function that failed.
    status : int, optional
        The FMI status code it returned.

    Attributes
    ----------
    result : cosim.results.Result or None
        The results recorded before the failure, set by the execution.
    """

    def __init__(
        self,
        slave: str,
        message: str,
        *,
        time: float | None = None,
        fmu_message: str | None = None,
        function: str | None = None,
        status: int | None = None,
    ) -> None:
        self.slave = slave
        self.message = message
        self.time = time
        self.fmu_message = fmu_message
        self.function = function
        self.status = status
        self.result: Any = None
        super().__init__(self._text())

    def _text(self) -> str:
        text = f"slave {self.slave!r}"
        if self.time is not None:
            text += f" at t = {self.time:.9g} s"
        text += f": {self.message}"
        if self.fmu_message:
            text += f" (FMU says: {self.fmu_message})"
        return text

    def with_time(self, time: float) -> "SlaveError":
        """Set the failure time if the slave did not know it, and return self."""
        if self.time is None:
            self.time = time
            self.args = (self._text(),)
        return self
