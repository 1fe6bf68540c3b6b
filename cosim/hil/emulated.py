"""Runs against the emulator: start it on a pty, and compare a HIL run with simulation.

:func:`compare_levelling` runs one scenario three ways — the FMU alone, the FMU with its
inputs delayed one step (:class:`~cosim.hil.delay.DelayedInputs`, the link's timing
without late frames) and against the emulated device — so the difference between the HIL
run and the FMU-only run can be split into what the latency explains and the rest.
"""

from __future__ import annotations

import copy
import select
import subprocess
import sys
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from cosim.api import prepare
from cosim.hil.delay import DelayedInputs
from cosim.hil.scenario import use_serial, values_only
from cosim.hil.slave import LATE_FLAG
from cosim.scenario import Scenario, load_scenario

__all__ = ["EmulatorProcess", "compare_levelling", "Comparison", "retimed"]


class EmulatorProcess:
    """``python -m cosim.hil.emulator --pty`` in a subprocess; ``.port`` is its pty.

    Parameters
    ----------
    fmu : path
    args : sequence of str
        More emulator options (``--rate 200``, ``--watchdog 50``).
    """

    def __init__(self, fmu: str | Path, *args: str, timeout: float = 20.0) -> None:
        cmd = [sys.executable, "-m", "cosim.hil.emulator", "--fmu", str(fmu), "--pty", *args]
        self.proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
        end = time.monotonic() + timeout
        line = ""
        while time.monotonic() < end and not line:
            ready, _, _ = select.select([self.proc.stdout], [], [], 0.1)
            if ready:
                line = self.proc.stdout.readline()
            if self.proc.poll() is not None and not line:
                break
        if not line.startswith("device: "):
            self.stop()
            raise RuntimeError(f"the emulator did not start ({' '.join(cmd)}): {line!r} {self.proc.stdout.read()}")
        self.port = line.split(" ", 1)[1].strip()
        #: what the emulator printed after its first line; drained so that it never blocks on a full pipe
        self.output: list[str] = []
        threading.Thread(target=lambda: self.output.extend(self.proc.stdout), daemon=True).start()

    def stop(self) -> None:
        """Terminate the emulator (closing its pty)."""
        if self.proc.poll() is None:
            self.proc.terminate()
            try:
                self.proc.wait(5)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()

    def __enter__(self) -> "EmulatorProcess":
        return self

    def __exit__(self, *exc: Any) -> None:
        self.stop()


def retimed(scenario: Scenario, step_size: float) -> Scenario:
    """A copy of ``scenario`` at another communication step: per-slave steps dropped, ``h_noise`` set."""
    sc = copy.deepcopy(scenario)
    sc.step_size = step_size
    for spec in sc.slaves.values():
        spec.step_size = spec.step_multiple = None
        if "h_noise" in spec.parameters:
            spec.parameters["h_noise"] = step_size
    return sc


@dataclass
class Comparison:
    """Runs of one scenario and how far apart they are (``variable``, RMS over common times).

    ``results``: ``fmu`` (the FMU alone), ``delayed`` (its inputs one step late: the link's
    design latency), ``hil`` (the host's record of the emulated device) and ``replay``
    (fmpy's ``simulate_fmu`` of the FMU driven by the inputs the device logged as applied at
    each tick: the device's own trajectory). ``replay - fmu`` is the effect of the actual
    latency; ``hil - replay`` is zero where the telemetry was on time and the staleness of
    the held samples where it was late.
    """

    variable: str
    late_flag: str
    results: dict[str, Any]
    statistics: dict[str, Any]
    latencies_ms: np.ndarray = field(repr=False, default_factory=lambda: np.empty(0))

    def series(self, run: str) -> tuple[np.ndarray, np.ndarray]:
        r = self.results[run]
        return np.asarray(r.time, float), np.asarray(r[self.variable], float)

    def difference(self, a: str, b: str, *, rows: str = "all") -> np.ndarray:
        """``a - b`` at the times both recorded (matched to the microsecond).

        ``rows``: ``"all"``, ``"on_time"`` (the HIL run's telemetry was on time, ``link_late``
        = 0) or ``"late"`` (its outputs held a previous sample).
        """
        (ta, ya), (tb, yb) = self.series(a), self.series(b)
        _, ia, ib = np.intersect1d(np.round(ta * 1e6).astype(np.int64), np.round(tb * 1e6).astype(np.int64),
                                   return_indices=True)
        d = ya[ia] - yb[ib]
        if rows != "all":
            hil = self.results["hil"]
            late = dict(zip(np.round(np.asarray(hil.time) * 1e6).astype(np.int64), np.asarray(hil[self.late_flag]) > 0))
            flags = np.array([late.get(t, False) for t in np.round(ta[ia] * 1e6).astype(np.int64)], dtype=bool)
            d = d[flags if rows == "late" else ~flags]
        return d

    def rms(self, a: str, b: str, *, rows: str = "all") -> float:
        """RMS of :meth:`difference` (NaN when no row is selected)."""
        d = self.difference(a, b, rows=rows)
        return float(np.sqrt(np.mean(d ** 2))) if d.size else float("nan")


class _Replay:
    """fmpy's result array with the ``[name]`` / ``.time`` access of a cosim Result."""

    def __init__(self, rows: np.ndarray, slave: str) -> None:
        self.rows, self.slave, self.time = rows, slave, rows["time"]

    def __getitem__(self, ref: str) -> np.ndarray:
        return self.rows[ref.partition(".")[2]]


def replay(fmu: str | Path, log_csv: str | Path, *, start_values: dict[str, Any], stop_time: float, step: float,
           outputs: list[str]) -> np.ndarray:
    """Simulate ``fmu`` with fmpy on the inputs the emulator logged (``--log``), sampled every ``step``."""
    import pandas as pd
    from fmpy import simulate_fmu

    log = pd.read_csv(log_csv).drop(columns="cmd_seq")
    log = log[log["time"] <= stop_time + step / 2]
    signals = np.rec.fromarrays([log[c].to_numpy(float) for c in log.columns], names=list(log.columns))
    return simulate_fmu(str(fmu), start_time=0.0, stop_time=stop_time, step_size=step, output_interval=step,
                        start_values=start_values, input=signals, output=outputs, fmi_type="CoSimulation")


def compare_levelling(scenario: str | Path | Scenario, fmu_args: tuple[str, ...] = (), *, slave: str = "platform",
                      stop_time: float | None = None, variable: str | None = None, link_timeout: float = 2.0,
                      workdir: str | Path | None = None) -> Comparison:
    """Run ``scenario`` with the FMU, with its inputs delayed one step, against the emulator, and replayed.

    The emulator is started here on a pty with ``--log`` (plus ``fmu_args``, e.g. ``("--rate", "200")``).
    ``link_timeout`` is longer than a real link's default (0.5 s): on a shared machine the
    emulator, a process like any other, can be starved of the CPU for that long. The device takes
    values only, so none of the runs has the derivative connections into ``slave``.
    """
    import tempfile

    base = copy.deepcopy(load_scenario(scenario) if not isinstance(scenario, Scenario) else scenario)
    values_only(base, slave)
    variable = variable or f"{slave}.theta"
    spec = base.slaves[slave]
    results = {"fmu": prepare(base, stop_time=stop_time, progress=False).run()}
    delayed = copy.deepcopy(base)
    from cosim.slaves.factory import open_fmu

    inner = open_fmu(slave, spec.fmu, spec.interface)
    inner.start_values = dict(spec.parameters)
    delayed.slaves[slave].instance, delayed.slaves[slave].fmu = DelayedInputs(inner), None
    results["delayed"] = prepare(delayed, stop_time=stop_time, progress=False).run()
    with tempfile.TemporaryDirectory(dir=workdir) as tmp:
        log_csv = Path(tmp) / "applied.csv"
        with EmulatorProcess(spec.fmu, "--log", str(log_csv), *fmu_args) as emu:
            hil = copy.deepcopy(base)
            use_serial(hil, {slave: emu.port})
            hil.slaves[slave].serial["link_timeout"] = link_timeout
            if hil.outputs is not None:
                hil.outputs = [*hil.outputs, f"{slave}.{LATE_FLAG}"]
            execution = prepare(hil, stop_time=stop_time, progress=False)
            device = execution.system.by_name[slave]
            results["hil"] = execution.run()
            end = time.monotonic() + 10
            while not log_csv.is_file() and time.monotonic() < end:  # written when the session stops
                time.sleep(0.05)
        r = results["hil"]
        stop = float(r.time[-1])
        step = float(r.info["step_size"])
        rows = replay(spec.fmu, log_csv, start_values=dict(spec.parameters), stop_time=stop, step=step,
                      outputs=[variable.partition(".")[2]])
    results["replay"] = _Replay(rows, slave)
    return Comparison(variable, f"{slave}.{LATE_FLAG}", results, r.statistics.as_dict(), np.asarray(device.latencies) * 1e3)
