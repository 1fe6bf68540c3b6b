"""Study functions the sweep tests run on the workers (``run = "tests.experiments.sweep_studies:NAME"``)."""

from __future__ import annotations

import os
import signal
import time

from cosim.block import PythonBlock


def quadratic(params: dict, seed: int) -> dict[str, float]:
    """(x - c)^2 with an arm-dependent gain; ``c`` comes from [constants]."""
    gain = {"raw": 1.0, "sage_husa": 2.0, "adaptive": 3.0}[params["arm"]]
    return {"y": gain * (params["x"] - params["c"]) ** 2 + 0.01 * seed, "arm_gain": gain}


def misbehave(params: dict, seed: int) -> dict[str, float]:
    """x = 0 works, 1 raises, 2 aborts the process (as a crashing FMU would), 3 hangs,
    4 kills the dask worker process itself (the parent of the run's process) and hangs."""
    x = params["x"]
    if x == 1:
        raise ValueError("x = 1 is not allowed")
    if x == 2:
        os.abort()
    if x == 3:
        time.sleep(600)
    if x == 4:
        os.kill(os.getppid(), signal.SIGKILL)
        time.sleep(600)  # the run process must notice that its worker is gone and exit by itself
    return {"y": float(x + seed)}


def logged(params: dict, seed: int) -> dict[str, float]:
    """Append one line per call to params["log"] (counts the runs that really ran); takes ~0.25 s."""
    with open(params["log"], "a") as f:
        f.write(f"{params['x']} {seed}\n")
    time.sleep(0.25)
    return {"y": float(params["x"] * 10 + seed)}


class Ramp(PythonBlock):
    """y = rate * t; calls os.abort() in its first step when rate == abort_at (a crashing slave)."""

    outputs = {"y": 0.0}
    parameters = {"rate": 1.0, "abort_at": -1.0}
    direct_feedthrough = False

    def step(self, t: float, dt: float) -> None:
        if self.p["rate"] == self.p["abort_at"]:
            os.abort()
        self["y"] = self.p["rate"] * (t + dt)
