"""The emulator's plant: an FMU stepped tick by tick through fmpy, apart from the master's slaves."""

from __future__ import annotations

import shutil
from pathlib import Path

__all__ = ["FmuPlant"]


class FmuPlant:
    """The emulated platform's physics: a Co-Simulation FMU through fmpy (FMI 2 or 3).

    Parameters
    ----------
    path : Path
        The ``.fmu``; refused with :class:`ValueError` if it is not one or has no
        Co-Simulation interface.
    """

    def __init__(self, path: Path) -> None:
        from fmpy import extract, read_model_description

        self.path = path
        try:
            self.md = read_model_description(str(path), validate=False)
        except Exception as exc:  # fmpy raises plain exceptions for files that are not FMUs
            raise ValueError(f"cannot read {path}: {exc}") from None
        if self.md.coSimulation is None:
            raise ValueError(f"{path.name} has no Co-Simulation interface (the emulator steps the FMU itself)")
        self.fmi3 = self.md.fmiVersion.startswith("3")
        self.unzip = extract(str(path))
        self.fmu = None

    def start(self, params: dict[int, float], inputs: dict[int, float]) -> None:
        """Instantiate and initialize at t = 0 with parameters and inputs by value reference."""
        from fmpy.fmi2 import FMU2Slave
        from fmpy.fmi3 import FMU3Slave

        cls = FMU3Slave if self.fmi3 else FMU2Slave
        self.fmu = cls(guid=self.md.guid, unzipDirectory=self.unzip,
                       modelIdentifier=self.md.coSimulation.modelIdentifier, instanceName="device")
        self.fmu.instantiate()
        if self.fmi3:
            self._set(params)
            self._set(inputs)
            self.fmu.enterInitializationMode(startTime=0.0)
        else:
            self.fmu.setupExperiment(startTime=0.0)
            self._set(params)
            self._set(inputs)
            self.fmu.enterInitializationMode()
        self.fmu.exitInitializationMode()
        self._get = self.fmu.getFloat64 if self.fmi3 else self.fmu.getReal
        self.t = 0.0

    def _set(self, values: dict[int, float]) -> None:
        if values:
            (self.fmu.setFloat64 if self.fmi3 else self.fmu.setReal)(list(values), list(values.values()))

    def set_inputs(self, vrs: list[int], values: list[float]) -> None:
        (self.fmu.setFloat64 if self.fmi3 else self.fmu.setReal)(vrs, values)

    def get(self, vrs: list[int]) -> list[float]:
        return self._get(vrs)

    def step(self, n: int, dt: float) -> None:
        """Advance from tick ``n`` to ``n + 1`` (times as n * dt, so no rounding accumulates)."""
        t0, t1 = n * dt, (n + 1) * dt
        self.fmu.doStep(t0, t1 - t0)
        self.t = t1

    def stop(self) -> None:
        """End the session (terminate and free the instance)."""
        fmu, self.fmu = self.fmu, None
        if fmu is not None:
            try:
                fmu.terminate()
            finally:
                fmu.freeInstance()

    def close(self) -> None:
        """Stop and remove the extracted FMU."""
        self.stop()
        shutil.rmtree(self.unzip, ignore_errors=True)
