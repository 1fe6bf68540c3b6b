"""Estimator benchmark: ``filter(zs)`` on one hour at 50 Hz, and the per-update cost as a block.

The baseline is a plain filterpy ``KalmanFilter`` predict/update loop on the same model and
data, timed in the same process; ratios are baseline time / our time.
"""

from __future__ import annotations

import time

import numpy as np
from filterpy.kalman import KalmanFilter as FilterpyKF
from statsmodels.tsa.arima_process import arma_generate_sample

from estimator.adaptive import FILTERS
from estimator.blocks import AdaptiveKalmanBlock, KalmanFilterBlock, SageHusaBlock
from estimator.statespace import arima_state_space

RATE, SECONDS = 50.0, 3600
AR, MA, SIGMA2, R = (0.6, -0.4, 0.3), (0.5,), 1e-4, 1e-2
BLOCK_SAMPLES = 20_000


def _data(n: int) -> np.ndarray:
    rng = np.random.default_rng(0)
    y = np.cumsum(arma_generate_sample(np.r_[1.0, -np.asarray(AR)], np.r_[1.0, MA], n, scale=np.sqrt(SIGMA2),
                                       distrvs=rng.standard_normal))
    return y + np.sqrt(R) * rng.standard_normal(n)


def _best_of(fn, repeats: int = 3) -> float:
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return min(times)


def _filterpy(model, zs) -> tuple[float, np.ndarray]:
    kf = FilterpyKF(dim_x=model.n, dim_z=1)
    kf.F, kf.H, kf.Q, kf.R = model.A, model.C[None, :], model.Q, np.array([[model.R]])
    kf.x, kf.P = model.x0[:, None].copy(), model.P0.copy()
    out = np.empty(zs.size)
    start = time.perf_counter()
    for k, z in enumerate(zs):
        kf.predict()
        kf.update(z)
        out[k] = kf.x[0, 0]
    return time.perf_counter() - start, out


def run() -> dict:
    n = int(RATE * SECONDS)
    zs = _data(n)
    model = arima_state_space(AR, MA, SIGMA2, d=1, r=R, dt=1.0 / RATE)
    base_time, base_est = _filterpy(model, zs)
    results = {"samples": n, "state_dim": model.n, "model": "ARIMA(3,1,1) + white noise",
               "filterpy_loop_s": base_time, "filterpy_per_update_us": 1e6 * base_time / n, "filters": {}}
    summary = [f"baseline filterpy KalmanFilter loop: {base_time:.2f} s for {n} samples "
               f"({1e6 * base_time / n:.1f} us/update)"]
    for name, cls in FILTERS.items():
        seconds = _best_of(lambda: cls.from_model(model).filter(zs))
        entry = {"filter_s": seconds, "ratio_vs_filterpy": base_time / seconds, "under_1s": seconds < 1.0}
        if name == "kf":
            entry["max_abs_diff_vs_filterpy"] = float(np.max(np.abs(cls.from_model(model).filter(zs).estimate - base_est)))
        results["filters"][name] = entry
        if name == "kf":
            summary.append(f"kf vs filterpy on the same data: max |estimate difference| "
                           f"{entry['max_abs_diff_vs_filterpy']:.1e}")
        summary.append(f"{name}: filter(zs) {seconds:.3f} s for {n} samples (target < 1 s), "
                       f"{base_time / seconds:.0f}x faster than the filterpy loop")
    for block_cls in (KalmanFilterBlock, SageHusaBlock, AdaptiveKalmanBlock):
        block = block_cls(model=model)
        block.initialize(0.0)
        dt = 1.0 / RATE
        start = time.perf_counter()
        for k in range(BLOCK_SAMPLES):
            block.set("z", zs[k])
            block.step(k * dt, dt)
        per_update = 1e6 * (time.perf_counter() - start) / BLOCK_SAMPLES
        results["filters"][block_cls.filter_class.name]["block_per_update_us"] = per_update
        filterpy_us = 1e6 * base_time / n
        summary.append(f"{block_cls.__name__}: {per_update:.1f} us per set+step vs {filterpy_us:.1f} us for one "
                       f"filterpy predict+update (ratio ours/filterpy {per_update / filterpy_us:.2f})")
    results["summary"] = summary
    return results


if __name__ == "__main__":
    for line in run()["summary"]:
        print(line)
