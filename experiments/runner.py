"""Run one case of a study: simulate a scenario and return its 50 Hz record in degrees."""

from __future__ import annotations

import json
import logging
import sys
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pandas as pd

import cosim
from experiments.errors import StudyError

__all__ = ["simulate", "write_json", "run_cli", "ANGLES"]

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


def _json_default(obj):
    if isinstance(obj, (np.floating, np.integer, np.bool_)):
        return obj.item()
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, tuple):
        return list(obj)
    raise TypeError(f"not JSON-serializable: {type(obj).__name__}")


def write_json(path: Path, data: dict) -> Path:
    """Write ``data`` as indented JSON (numpy scalars and arrays as numbers and lists)."""
    path = Path(path)
    path.write_text(json.dumps(data, indent=2, default=_json_default))
    return path


def run_cli(study: Callable[[], dict], out: Path) -> int:
    """A study's command line: quiet logging, run ``study()``, print where its report is; a StudyError is one line, status 2."""
    logging.basicConfig(level=logging.WARNING, format="%(asctime)s %(name)s: %(message)s", datefmt="%H:%M:%S")
    import distributed  # noqa: F401  (its import sets its loggers' levels from dask's config; quiet them after)

    for name in [n for n in logging.root.manager.loggerDict if n.split(".")[0] in ("distributed", "bokeh", "tornado")]:
        logging.getLogger(name).setLevel(logging.ERROR)  # the cluster's connection chatter
    try:
        summary = study()
    except StudyError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    print(f"report: {Path(out) / 'report.md'} ({summary['wall_time']:.0f} s)")
    return 0
