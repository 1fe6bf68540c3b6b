"""Run one case of a study: simulate a scenario and return its 50 Hz record in degrees."""

from __future__ import annotations

import logging
import time

import numpy as np
import pandas as pd

import cosim

__all__ = ["simulate", "ANGLES"]

log = logging.getLogger(__name__)

#: Recorded angles converted from radians to degrees (when recorded).
ANGLES = ("platform.theta", "platform.theta_acc", "platform.phi_enc", "platform.theta_pos", "controller.measurement",
          "controller.reference", "aircraft.theta_b")


def simulate(scenario: dict, *, stop_time: float, seed: int, label: str, sample_rate: float = 50.0) -> pd.DataFrame:
    """Run one case; the record at ``sample_rate`` with the initial sample dropped, angles in degrees."""
    t0 = time.perf_counter()
    result = cosim.simulate(scenario, stop_time=stop_time, seed=seed, output_interval=1.0 / sample_rate,
                            progress=False)
    df = result.to_pandas().iloc[1:]
    for name in ANGLES:
        if name in df:
            df[name] = np.degrees(df[name])
    log.info("%s: %.0f s simulated in %.1f s", label, stop_time, time.perf_counter() - t0)
    return df
