"""Estimator benchmark: ``filter(zs)`` on one hour at 50 Hz, the per-update cost as a block, and the trials.

The baseline is a plain filterpy ``KalmanFilter`` predict/update loop on the same model and
data, timed in the same process; ratios are baseline time / our time, of the medians over
:data:`REPEATS` runs. The trials of :mod:`estimator.trials` (R step, levelling transient, 10⁶
samples with outliers) are deterministic, so each runs once; the tests bound the same figures.
The generated blocks of ``docs/estimator.md`` are rewritten from these results.
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np
from filterpy.kalman import KalmanFilter as FilterpyKF
from statsmodels.tsa.arima_process import arma_generate_sample

from bench.docs import fmt, spread, write_block
from estimator import trials
from estimator.adaptive import FILTERS
from estimator.blocks import AdaptiveKalmanBlock, KalmanFilterBlock, SageHusaBlock
from estimator.statespace import arima_state_space

RATE, SECONDS = 50.0, 3600
AR, MA, SIGMA2, R = (0.6, -0.4, 0.3), (0.5,), 1e-4, 1e-2
BLOCK_SAMPLES = 20_000
REPEATS = 5
DOCS = Path(__file__).resolve().parents[1] / "docs" / "estimator.md"


def _data(n: int) -> np.ndarray:
    rng = np.random.default_rng(0)
    y = np.cumsum(arma_generate_sample(np.r_[1.0, -np.asarray(AR)], np.r_[1.0, MA], n, scale=np.sqrt(SIGMA2),
                                       distrvs=rng.standard_normal))
    return y + np.sqrt(R) * rng.standard_normal(n)


def _repeated(fn) -> dict:
    """:func:`~bench.docs.spread` of the seconds ``fn()`` takes over :data:`REPEATS` calls."""
    times = []
    for _ in range(REPEATS):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return spread(times)


def _filterpy(model, zs) -> np.ndarray:
    kf = FilterpyKF(dim_x=model.n, dim_z=1)
    kf.F, kf.H, kf.Q, kf.R = model.A, model.C[None, :], model.Q, np.array([[model.R]])
    kf.x, kf.P = model.x0[:, None].copy(), model.P0.copy()
    out = np.empty(zs.size)
    for k, z in enumerate(zs):
        kf.predict()
        kf.update(z)
        out[k] = kf.x[0, 0]
    return out


def _block_steps(block_cls, model, zs) -> None:
    block = block_cls(model=model)
    block.initialize(0.0)
    dt = 1.0 / RATE
    for k in range(BLOCK_SAMPLES):
        block.set("z", zs[k])
        block.step(k * dt, dt)


def run() -> dict:
    n = int(RATE * SECONDS)
    zs = _data(n)
    model = arima_state_space(AR, MA, SIGMA2, d=1, r=R, dt=1.0 / RATE)
    base = _repeated(lambda: _filterpy(model, zs))
    base_s, base_us = base["median"], 1e6 * base["median"] / n
    results = {"samples": n, "state_dim": model.n, "model": "ARIMA(3,1,1) + white noise", "repeats": REPEATS,
               "filterpy_loop_s": base, "filterpy_per_update_us": base_us, "filters": {}}
    summary = [f"baseline filterpy KalmanFilter loop: {fmt(base, 2)} s for {n} samples ({base_us:.1f} us/update)"]
    for name, cls in FILTERS.items():
        seconds = _repeated(lambda: cls.from_model(model).filter(zs))
        entry = {"filter_s": seconds, "ratio_vs_filterpy": base_s / seconds["median"],
                 "under_1s": seconds["median"] < 1.0}
        if name == "kf":
            diff = np.max(np.abs(cls.from_model(model).filter(zs).estimate - _filterpy(model, zs)))
            entry["max_abs_diff_vs_filterpy"] = float(diff)
            summary.append(f"kf vs filterpy on the same data: max |estimate difference| {diff:.1e}")
        results["filters"][name] = entry
        summary.append(f"{name}: filter(zs) {fmt(seconds, 3)} s for {n} samples (target < 1 s), "
                       f"{entry['ratio_vs_filterpy']:.0f}x faster than the filterpy loop")
    for block_cls in (KalmanFilterBlock, SageHusaBlock, AdaptiveKalmanBlock):
        t = _repeated(lambda: _block_steps(block_cls, model, zs))
        per_update = {k: 1e6 * v / BLOCK_SAMPLES if k != "n" else v for k, v in t.items()}
        results["filters"][block_cls.filter_class.name]["block_per_update_us"] = per_update
        summary.append(f"{block_cls.__name__}: {fmt(per_update)} us per set+step vs {base_us:.1f} us for one "
                       f"filterpy predict+update (ratio ours/filterpy {per_update['median'] / base_us:.2f})")
    results["trials"] = {"tracking": trials.tracking_trial(), "transient": trials.transient_trial(),
                         "outliers": trials.outlier_trial()}
    blocks = {"estimator": docs_table(results),
              "estimator-tracking": tracking_block(results["trials"]["tracking"]),
              "estimator-transient": transient_block(results["trials"]["transient"]),
              "estimator-outliers": outlier_block(results["trials"]["outliers"])}
    summary += [line for name, text in blocks.items() if name != "estimator" for line in _table_rows(name, text)]
    results["summary"] = summary
    for name, text in blocks.items():
        write_block(DOCS, name, text)
    return results


def docs_table(res: dict) -> str:
    """The benchmark table of ``docs/estimator.md`` from a :func:`run` result."""
    base = res["filterpy_loop_s"]
    lines = [f"Generated by `python -m bench estimator` ({time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}; "
             f"{res['model']}, n = {res['state_dim']}, {res['samples']:,} samples = 1 h at 50 Hz; median (min–max) of "
             f"{res['repeats']} runs on a shared 2-core machine):", "",
             f"| | filter(zs), s | vs filterpy loop ({fmt(base, 2)} s) | block set+step, µs |", "|---|---|---|---|"]
    lines += [f"| {name} | {fmt(f['filter_s'], 3)} | {f['ratio_vs_filterpy']:.0f}× faster | "
              f"{fmt(f['block_per_update_us'])} |" for name, f in res["filters"].items()]
    lines += ["", f"filterpy: {res['filterpy_per_update_us']:.1f} µs per predict+update in the same run."]
    return "\n".join(lines)


def _stamp() -> str:
    """When a block was generated (UTC, to the minute)."""
    return time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())


def _sci(x: float, digits: int = 0) -> str:
    """``1e−4``-style scientific notation (no exponent padding, a real minus sign)."""
    mantissa, exponent = f"{x:.{digits}e}".split("e")
    return f"{mantissa}e{int(exponent)}".replace("-", "−")


def _g(x: float, digits: int = 3) -> str:
    """``digits`` significant figures, no exponent for the magnitudes of these tables."""
    return f"{x:#.{digits}g}".rstrip(".") if abs(x) < 10 ** digits else f"{x:.0f}"


def _pct(x: float, digits: int = 0) -> str:
    """A share as a percentage, the docs' way (``80 %``)."""
    return f"{100 * x:.{digits}f} %"


def _table_rows(name: str, text: str) -> list[str]:
    """The summary lines of a generated block: its table rows, named."""
    return [f"{name}: {line}" for line in text.splitlines() if line.startswith("| ") and not line.startswith("| |")]


def _generated(source: str, test: str) -> str:
    """The start of a trial block's header: provenance, and why one run suffices."""
    return (f"Generated by `python -m bench estimator` ({_stamp()}; one run: the trial is deterministic, fixed "
            f"seeds) from `estimator.trials.{source}`, whose figures `{test}` bounds")


def tracking_block(res: dict) -> str:
    """The tracking-test table of ``docs/estimator.md`` from :func:`estimator.trials.tracking_trial`."""
    t = trials
    sh, ours = res["parameters"]["sage-husa"], res["parameters"]["adaptive"]
    lines = [f"{_generated('tracking_trial', 'tests/estimator/test_estimator_adaptation.py')}: "
             f"σ² = {_sci(t.SIGMA2)}, R {_sci(t.R1)} → {_sci(t.R2)} at sample {t.STEP_AT} of {t.STEP_SAMPLES}, "
             f"ensemble of {len(t.STEP_SEEDS)} seeds, b = {t.B}, default R_max = {sh['r_max'] / t.R1:.0f} R₀ and "
             f"κ = {ours['gate']}:", "",
             f"| | samples to {_pct(t.SETTLED)} of new R | R̂/R steady (mean, spread) | state MSE steady | "
             f"state MSE {t.AFTER_STEP} samples after step | R̂/new R, from {t.LATE} samples after step |",
             "|---|---|---|---|---|---|"]
    for name in ("sage-husa", "adaptive"):
        f = res[name]
        settling = f"{f['settling']}" + (f" (analytic {res['analytic_settling']:.0f})" if name == "sage-husa" else "")
        lines.append(f"| {name} | {settling} | {f['r_steady_mean']:.3f}, {f['r_steady_spread']:.3f} | "
                     f"{_sci(f['mse_steady'], 4)} | {_sci(f['mse_after_step'], 2)} | {f['r_late_mean']:.3f} |")
    lines += ["", f"Steady: samples {t.STEADY.start}–{t.STEADY.stop - 1}, where ours keeps b_k = b on "
                  f"{_pct(res['adaptive']['b_steady_fraction'], 1)} of the samples (all seeds)."]
    return "\n".join(lines)


def transient_block(res: dict) -> str:
    """The levelling-transient table of ``docs/estimator.md`` from :func:`estimator.trials.transient_trial`."""
    t = trials
    r_max = res["parameters"]["sage-husa"]["r_max"] / res["model_r"]
    order = "({},{},{})".format(*t.LEVEL_ORDER)
    lines = [f"{_generated('transient_trial', 'tests/estimator/test_estimator_tracking.py')}: "
             f"{t.LEVEL_HEIGHT:g}° held for {t.LEVEL_T0:g} s, then {t.LEVEL_HEIGHT:g}°·exp(−t/{t.LEVEL_TAU:g} s), "
             f"plus the ARIMA{order} error identified in the levelling study (σ² = {t.LEVEL_SIGMA2:g} deg²) and "
             f"white noise (R = {t.LEVEL_R:g} deg²), {t.LEVEL_RATE:g} Hz; filter model (ARIMA{order} + white noise) "
             f"fitted on a separate static record of {t.LEVEL_STATIC_SAMPLES} samples (its R = "
             f"{res['model_r']:.2g} deg² is the R below); "
             f"{len(t.LEVEL_SEEDS)} seeds, ensemble means, errors against signal + ARIMA error:", "",
             f"| | RMS error, first {t.LEVEL_TRANSIENT_S:g} s | time to half-way ({t.LEVEL_HEIGHT / 2:g}°) | "
             f"peak R̂ / R | RMS error, steady (from {t.LEVEL_STEADY_AFTER_S:g} s after the start) |",
             "|---|---|---|---|---|"]
    for name in ("raw", "sage-husa", "adaptive"):
        f = res[name]
        peak = "—" if "r_max" not in f else _g(f["r_max"], 2 if f["r_max"] < 10 else 3)
        if "r_max" in f and abs(f["r_max"] - r_max) <= 1e-6 * r_max:
            peak += " (= R_max)"
        lines.append(f"| {name} | {_g(f['transient'])}° | {_g(f['lag'])} s | {peak} | {_g(f['steady'])}° |")
    lines += ["", f"Ours' fading factor λ_k > 1 on {_pct(res['fading_transient'], 1)} of the samples of the first "
                  f"{t.LEVEL_TRANSIENT_S:g} s and on {_pct(res['fading_steady'], 2)} of the steady ones."]
    return "\n".join(lines)


def outlier_block(res: dict) -> str:
    """The 10⁶-sample table of ``docs/estimator.md`` from :func:`estimator.trials.outlier_trial`."""
    t = trials
    r_max = res["parameters"]["sage-husa"]["r_max"] / t.R1
    lines = [f"{_generated('outlier_trial', 'tests/estimator/test_estimator_adaptation.py')}: "
             f"{t.LONG_SAMPLES:,} samples, noise level switching {t.R2 / t.R1:g}× (R {_sci(t.R1)} ↔ {_sci(t.R2)}) "
             f"every {t.LONG_SWITCH:,} samples, {t.LONG_SPIKES} spikes of {t.LONG_SPIKE_SIGMAS:g}σ "
             f"(σ² = {_sci(t.R2)}); "
             f"MSE against truth on the samples without a spike (raw measurement: {res['raw_mse']:.4f}):", "",
             f"| | MSE, R_max = {r_max:.0f} R₀ (default) | MSE, R_max = ∞ | MSE 2nd half / 1st half | "
             f"updates at R_max | finite, R̂ > 0, P > 0 |", "|---|---|---|---|---|---|"]
    for name, label in (("kf", "kf (fixed R)"), ("sage-husa", "sage-husa"), ("adaptive", "adaptive")):
        f = res[name]
        unbounded = f"{res['unbounded'][name]['mse']:.4f}" if name in res["unbounded"] else "— (no R̂)"
        ok = f["finite"] and f["min_variance"] > 0 and f["min_r_hat"] > 0 and f["min_eig_p"] > 0
        lines.append(f"| {label} | {f['mse']:.4f} | {unbounded} | {f['halves'][1] / f['halves'][0]:.2f} | "
                     f"{f.get('capped', '—')} | {'yes' if ok else 'NO'} |")
    return "\n".join(lines)


if __name__ == "__main__":
    for line in run()["summary"]:
        print(line)
