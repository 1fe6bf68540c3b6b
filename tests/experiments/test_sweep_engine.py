"""The sweep engine on real dask clusters: rows, agreement with `cosim run`, failures, resuming."""

from __future__ import annotations

import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from experiments.sweep import run_sweep

ROOT = Path(__file__).resolve().parents[2]
SCENARIO = ROOT / "experiments" / "scenarios" / "pitch_levelling.toml"
STUDIES = "tests.experiments.sweep_studies"

#: A short scenario sweep: 2 gains x 2 seeds of 1 s of the levelling loop.
SCENARIO_SWEEP = {
    "name": "pitch_short", "scenario": str(SCENARIO), "stop_time": 1.0, "seeds": [1, 2],
    "parameters": {"controller.kp": [120.0, 240.0]},
    "metrics": {"rms_theta": {"function": "rms", "variable": "platform.theta", "after": 0.5},
                "peak_u": {"function": "max_abs", "variable": "controller.u"},
                "mean_w": {"function": "experiments.metrics:mean", "variable": "platform.w", "before": 0.5}},
}


@pytest.fixture(scope="module")
def scenario_table(tmp_path_factory):
    out = tmp_path_factory.mktemp("sweep") / "pitch_short"
    return out, run_sweep(SCENARIO_SWEEP, workers=2, out=out, progress=False)


def test_study_function_sweep_gives_one_row_per_point_and_seed(tmp_path):
    sweep = {"name": "quad", "run": f"{STUDIES}:quadratic", "seeds": 2, "constants": {"c": 1.0},
             "parameters": {"x": {"low": 0.0, "high": 2.0, "num": 3}, "arm": ["raw", "sage_husa", "adaptive"]}}
    df = run_sweep(sweep, workers=2, out=tmp_path, progress=False)
    assert len(df) == 3 * 3 * 2 and set(df["status"]) == {"ok"}
    assert list(df.columns[:3]) == ["x", "arm", "seed"]
    gains = {"raw": 1.0, "sage_husa": 2.0, "adaptive": 3.0}
    expected = [gains[a] * (x - 1.0) ** 2 + 0.01 * s for x, a, s in zip(df["x"], df["arm"], df["seed"])]
    np.testing.assert_allclose(df["y"], expected, rtol=0, atol=1e-15)
    assert sorted(set(df["seed"])) == [1, 2] and df["worker"].str.startswith("tcp://").all()
    on_disk = pd.read_parquet(tmp_path / "runs.parquet")
    pd.testing.assert_frame_equal(on_disk, df)


def test_scenario_sweep_equals_cosim_run_point_by_point(scenario_table, tmp_path):
    _, df = scenario_table
    assert len(df) == 4 and set(df["status"]) == {"ok"}, df[["status", "error"]]
    for _, row in df.iterrows():
        out = tmp_path / f"kp{row['controller.kp']:g}_s{row['seed']}"
        subprocess.run([sys.executable, "-m", "cosim", "run", str(SCENARIO), "--seed", str(row["seed"]),
                        "--set", f"controller.kp={row['controller.kp']!r}", "--stop-time", "1.0", "--out", str(out),
                        "--no-progress"], check=True, capture_output=True, cwd=ROOT)
        ts = pd.read_csv(out / "pitch_levelling.csv")
        t = ts["time"].to_numpy()
        # independent of experiments.metrics: plain numpy on the CSV that `cosim run` wrote
        rms = math.sqrt(np.mean(ts["platform.theta"].to_numpy()[t >= 0.5] ** 2))
        peak = np.max(np.abs(ts["controller.u"].to_numpy()))
        mean_w = np.mean(ts["platform.w"].to_numpy()[t <= 0.5])
        assert row["rms_theta"] == pytest.approx(rms, rel=1e-12, abs=0)
        assert row["peak_u"] == pytest.approx(peak, rel=1e-12, abs=0)
        assert row["mean_w"] == pytest.approx(mean_w, rel=1e-12, abs=1e-300)
    # the seeds matter and the gains matter (a sweep that ignored --set or --seed would fail here)
    assert df["rms_theta"].nunique() == 4
