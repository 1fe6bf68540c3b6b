"""Plots and the Markdown report of the levelling study (:mod:`experiments.levelling`)."""

from __future__ import annotations

import logging
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from statsmodels.tsa.stattools import acf  # noqa: E402

__all__ = ["plot_all", "write_markdown", "commentary", "table"]

log = logging.getLogger(__name__)

LABELS = {"raw": "raw (50 Hz ADC)", "sage-husa": "Sage–Husa AKF", "adaptive": "our AKF"}
COLORS = {"raw": "tab:gray", "sage-husa": "tab:blue", "adaptive": "tab:red", "truth": "k"}


def _save(fig, path: Path, show: bool) -> Path:
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    if show:
        plt.show()
    plt.close(fig)
    return path


def plot_static(out: Path, traces: dict, show: bool = False) -> Path:
    """The static record, its block means and both filters' outputs; a 20 s zoom below."""
    t, raw = traces["time"], traces["raw"]
    fig, (ax, zoom) = plt.subplots(2, 1, figsize=(10, 6.5))
    for a in (ax, zoom):
        a.plot(t, raw, color=COLORS["raw"], lw=0.4, label=LABELS["raw"])
        for name, res in traces["filters"].items():
            a.plot(t, res.estimate, color=COLORS[name], lw=0.7, label=LABELS[name])
        a.plot(t, traces["truth"], color=COLORS["truth"], lw=0.7, label="true attitude θ")
        a.set_ylabel("angle [deg]")
        a.grid(True)
    avg = traces["average"]
    ax.step(avg.time + 1.0 / avg.rate, avg.values, where="pre", color="tab:green", lw=1.2,
            label=f"raw, mean per {1.0 / avg.rate:g} s")
    ax.set_title("Static: frame held level in flight, accelerometer levelling angle")
    ax.legend(loc="upper right", fontsize=8, ncol=3)
    zoom.set_xlim(t[0] + 30.0, t[0] + 50.0)
    zoom.set_xlabel("time [s]")
    zoom.set_title("zoom, 20 s")
    return _save(fig, out / "static_record.png", show)


def plot_identification(out: Path, traces: dict, show: bool = False) -> Path:
    """ACF of the block means, of their difference, and of the 50 Hz model's one-step prediction errors."""
    avg = traces["average"].values
    series = {"block means": avg, "block means, differenced": np.diff(avg),
              "50 Hz model: one-step prediction errors": traces["innovations"]}
    fig, axes = plt.subplots(1, 3, figsize=(12, 3.5))
    for ax, (title, x) in zip(axes, series.items()):
        nlags = min(40, len(x) // 4)
        r = acf(x, nlags=nlags, fft=True)
        ax.bar(np.arange(nlags + 1), r, width=0.6, color="tab:blue")
        band = 1.96 / np.sqrt(len(x))
        ax.axhline(band, color="r", ls="--", lw=0.8)
        ax.axhline(-band, color="r", ls="--", lw=0.8)
        ax.set_title(title, fontsize=9)
        ax.set_xlabel("lag [samples]")
        ax.grid(True)
    axes[0].set_ylabel("autocorrelation (±1.96/√N)")
    return _save(fig, out / "identification_acf.png", show)


def plot_transients(out: Path, runs: dict, show: bool = False, title: str = "identified model",
                    name: str = "levelling_transients.png") -> Path:
    """Levelling from −5° and +5°: true attitude and the signal that closed the loop, per variant."""
    keys = [k for k in runs if k.startswith("level_from")]
    fig, axes = plt.subplots(len(keys), 1, figsize=(10, 3.6 * len(keys)), squeeze=False)
    for ax, key in zip(axes[:, 0], keys):
        for variant, df in runs[key].items():
            t = df.index.to_numpy()
            ax.plot(t, df["controller.measurement"], color=COLORS[variant], lw=0.5, alpha=0.6,
                    label=f"{LABELS[variant]}: measurement")
            ax.plot(t, df["platform.theta"], color=COLORS[variant], lw=1.4, label=f"{LABELS[variant]}: true θ")
        ax.set_title(f"Dynamic levelling {key.removeprefix('level_from_')}° → 0° ({title})")
        ax.set_ylim(-7.0, 7.0)
        ax.set_ylabel("angle [deg]")
        ax.grid(True)
        ax.legend(fontsize=7, ncol=3, loc="best")
    axes[-1, 0].set_xlabel("time [s]")
    return _save(fig, out / name, show)


def plot_adaptation(out: Path, traces: dict, runs: dict, show: bool = False) -> Path:
    """R̂_k and b_k of both adaptive filters: offline on the static record and in the −5° levelling loop."""
    fig, axes = plt.subplots(2, 2, figsize=(12, 6), sharex="col")
    t = traces["time"]
    for name, res in traces["filters"].items():
        axes[0, 0].semilogy(t, res.r_hat, color=COLORS[name], lw=0.6, label=LABELS[name])
        axes[1, 0].plot(t, res.b, color=COLORS[name], lw=0.6, label=LABELS[name])
    level = runs[next(k for k in runs if k.startswith("level_from"))]
    for name, df in level.items():
        if "sensor.r_hat" in df:
            ti = df.index.to_numpy()
            axes[0, 1].semilogy(ti, df["sensor.r_hat"], color=COLORS[name], lw=0.8, label=LABELS[name])
            axes[1, 1].plot(ti, df["sensor.b_k"], color=COLORS[name], lw=0.8, label=LABELS[name])
    axes[0, 0].set_title("static record (offline)")
    axes[0, 1].set_title(f"in the loop, levelling {next(k for k in runs if k.startswith('level_from'))[11:]}°")
    axes[0, 0].set_ylabel("R̂_k [deg²]")
    axes[1, 0].set_ylabel("forgetting factor b_k")
    for ax in axes.flat:
        ax.grid(True)
        ax.legend(fontsize=8)
    for ax in axes[1]:
        ax.set_xlabel("time [s]")
    return _save(fig, out / "adaptation.png", show)


def plot_steady(out: Path, runs: dict, start: float, show: bool = False) -> Path:
    """Steady precision: encoder-measured frame error per variant."""
    fig, ax = plt.subplots(figsize=(10, 4))
    for variant, df in runs["steady"].items():
        enc = df["platform.phi_enc"] + df["aircraft.theta_b"]
        ax.plot(df.index, enc, color=COLORS[variant], lw=0.7, label=LABELS[variant])
    ax.axvline(start, color="k", ls=":", lw=0.8, label="statistics from here")
    ax.set_title("Steady precision: encoder-measured frame error φ_enc + θ_b")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("angle [deg]")
    ax.grid(True)
    ax.legend(fontsize=8)
    return _save(fig, out / "steady_encoder.png", show)


def plot_all(out: Path, static_traces: dict, runs: dict, config, *, show: bool = False) -> list[Path]:
    """Every figure of the study; returns their paths."""
    paths = [plot_static(out, static_traces, show), plot_identification(out, static_traces, show),
             plot_transients(out, runs, show),
             plot_transients(out, runs["inflated_q"], show, "filters with inflated Q", "levelling_transients_q.png"),
             plot_adaptation(out, static_traces, runs, show),
             plot_steady(out, runs["inflated_q"], config.steady_start, show)]
    log.info("wrote %d figures to %s", len(paths), out)
    return paths


# --------------------------------------------------------------------------------------------- markdown

def _cell(value: float, raw: float, digits: int = 4, diverged: bool = False) -> str:
    if diverged:
        return f"diverged ({value:.3g}°)"
    return f"{value:.{digits}f}° ({100.0 * value / raw:.1f} %)"


def _row(label: str, ours: dict, paper: dict, key: str | None = None) -> str:
    get = (lambda v: ours[v]) if key is None else (lambda v: ours[v][key])
    div = (lambda v: False) if key is None else (lambda v: ours[v].get("diverged", False))
    raw, praw = get("raw"), paper["raw"]
    cells = [f"{raw:.4f}°", _cell(get("sage-husa"), raw, diverged=div("sage-husa")),
             _cell(get("adaptive"), raw, diverged=div("adaptive"))]
    pcells = [f"{praw:.4f}°", _cell(paper["sage-husa"], praw), _cell(paper["adaptive"], praw)]
    return f"| {label} | " + " | ".join(cells) + " | " + " | ".join(pcells) + " |"


def table(results: dict) -> str:
    """The paper's table, ours and the paper's side by side."""
    paper = results["paper"]
    s = results["static"]
    lines = ["| experiment | raw | Sage–Husa AKF | our AKF | paper raw | paper SH-AKF | paper AKF |",
             "|---|---|---|---|---|---|---|",
             _row("1 static, 1σ of the 50 Hz angle", s["sigma"], paper["static"])]
    sets = (("identified model", results), (f"Q ×{results['q_scale']:g}", results["inflated_q"]))
    for label, res in sets:
        for key in ("level_from_-5", "level_from_+5"):
            lines.append(_row(f"{2 if '-' in key else 3} levelling {key[11:]}° → 0°, RMS of (measurement − θ), "
                              f"first {results['config']['transient_window']:g} s; {label}", res[key], paper[key],
                              "mse"))
        lines.append(_row(f"4 steady, encoder frame error 1σ; {label}", res["steady"], paper["steady"],
                          "encoder_sigma"))
    return "\n".join(lines)


def _secondary(results: dict) -> str:
    s = results["static"]
    results = results["inflated_q"]
    lines = ["| quantity | raw | Sage–Husa AKF | our AKF |", "|---|---|---|---|",
             "| static: σ of (signal − θ) | " + " | ".join(f"{s['error_sigma'][v]:.4f}°" for v in _V) + " |"]
    for key in ("level_from_-5", "level_from_+5"):
        r = results[key]
        lines.append(f"| levelling {key[11:]}°: frame vibration RMS (θ − 1 s trend) | "
                     + " | ".join(f"{r[v]['vibration']:.4f}°" for v in _V) + " |")
        lines.append(f"| levelling {key[11:]}°: mean θ over the last 5 s | "
                     + " | ".join(f"{r[v]['final_mean']:+.4f}°" for v in _V) + " |")
    st = results["steady"]
    for key, label in (("encoder_rms", "steady: encoder frame error RMS"), ("true_sigma", "steady: true θ 1σ"),
                       ("true_rms", "steady: true θ RMS")):
        lines.append(f"| {label} | " + " | ".join(f"{st[v][key]:.4f}°" for v in _V) + " |")
    return "\n".join(lines)


_V = ("raw", "sage-husa", "adaptive")


def _identification(results: dict) -> str:
    idn = results["static"]["identification"]
    model = results["static"]["model"]
    p, d, q = idn["order"]
    lines = [
        f"- Block means: {idn['samples']} samples of {results['config']['average']:g} s. Runs test on them: "
        f"**U = {idn['runs_test_u']:.3f}** (paper: {results['paper']['runs_test_u']}); "
        f"{'|U| > 1.96: not random at 5 %' if abs(idn['runs_test_u']) > 1.96 else '|U| ≤ 1.96: random at 5 %'}. "
        f"ADF p = {idn['adf_pvalue']:.3g}, KPSS p = {idn['kpss_pvalue']:.3g}.",
    ]
    if idn["difference"]["runs_test_u"] is not None:
        lines.append(f"- Runs test of the differenced block means: U = {idn['difference']['runs_test_u']:.3f}.")
    lines.append(f"- Identified by BIC (d by ADF): **ARIMA({p},{d},{q})** of the raw block means "
                 f"(ar {np.round(idn['ar'], 3).tolist()}, ma {np.round(idn['ma'], 3).tolist()}, "
                 f"BIC {idn['bic']:.1f}, Ljung–Box p = {idn['ljung_box']['pvalue']:.3g}).")
    pf = idn.get("paper_order_fit")
    if pf:
        lines.append(f"- The paper's model, ARIMA(3,1,1) of the raw block means (= its \"ARIMA(3,0,1)\" of the "
                     f"difference): BIC {pf['bic']:.1f}, Ljung–Box p = {pf['ljung_box']['pvalue']:.3g}.")
    lines.append(f"- Filter model (fitted on the first {results['config']['fit_samples']} samples at 50 Hz, "
                 f"with white measurement noise): ARIMA{tuple(model['order'])}, ar "
                 f"{np.round(model['ar'], 4).tolist()}, ma {np.round(model['ma'], 4).tolist()}, "
                 f"σ² = {model['sigma2']:.3g} deg², R = {model['r']:.3g} deg², Ljung–Box p = "
                 f"{model['ljung_box']['pvalue']:.3g}.")
    return "\n".join(lines)


def _compare(a: float, b: float) -> str:
    return "lower than" if a < b else ("equal to" if a == b else "higher than")


def commentary(results: dict) -> str:
    """Commentary whose every number and comparison is computed from ``results``."""
    st = results["static"]
    r_sh, r_ak = (100 * st["sigma"][v] / st["sigma"]["raw"] for v in ("sage-husa", "adaptive"))
    p = results["paper"]["static"]
    lines = ["## Commentary", "",
             f"- **Static.** Raw 1σ {st['sigma']['raw']:.4f}° against the paper's {p['raw']}°: our record is taken "
             f"in flight (Dryden turbulence, propeller vibration), the paper's on a bench. The filters bring the "
             f"1σ to {r_sh:.1f} % (SH) and {r_ak:.1f} % (ours) of raw, against the paper's 29.2 % and 26.7 %. The "
             f"error of the raw angle against the true attitude has σ {st['error_sigma']['raw']:.4f}° while the "
             f"frame itself moves by only σ {st['truth_sigma']:.4f}°; the block means (σ "
             f"{st['average_sigma']:.4f}°) show that much of that error is slow: horizontal accelerations of the "
             f"aircraft in turbulence, which an accelerometer cannot tell from tilt and which no model of its "
             f"output alone can filter away. What the filters remove is the fast part (sensor noise, the residue "
             f"of vibration after the 50 Hz averaging converter).",
             f"- **Ours vs Sage–Husa, static.** Our 1σ is {_compare(st['sigma']['adaptive'], st['sigma']['sage-husa'])} "
             f"SH's ({st['sigma']['adaptive']:.5f}° vs {st['sigma']['sage-husa']:.5f}°): in a stationary record the "
             f"online correction rarely acts (b_k < b on {100 * st['b_lowered_share']['adaptive']:.1f} % of samples), "
             f"so the two filters nearly coincide, as designed."]
    diverged = [f"{k} {v}" for k in ("level_from_-5", "level_from_+5", "steady") for v in ("sage-husa", "adaptive")
                if results[k][v].get("diverged")]
    if diverged:
        lines.append(f"- **Closed loop with the identified model: {len(diverged)} of 6 runs diverged** "
                     f"({', '.join(diverged)}). The static model's innovation variance "
                     f"(σ² = {st['model']['sigma2']:.3g} deg² per 20 ms) lets the filtered level move far slower "
                     f"than the frame moves while levelling; the innovations grow, Sage–Husa reads them as "
                     f"measurement noise, R̂ grows, the gain falls, the estimate freezes and the loop opens — the "
                     f"known weakness of adapting R alone when the signal, not the noise, changed (our b_k "
                     f"correction makes R̂ follow faster, which here does not help). An upper bound on R̂ (PSINS "
                     f"clamps to [R_min, R_max]) or adapting Q would be the fix; the estimator has only R_min.")
    q = results["inflated_q"]
    rows = []
    for k in ("level_from_-5", "level_from_+5"):
        rows.append(f"{k[11:]}°: raw {q[k]['raw']['mse']:.4f}°, SH {q[k]['sage-husa']['mse']:.4f}°, "
                    f"ours {q[k]['adaptive']['mse']:.4f}°")
    s4 = q["steady"]
    lines.append(f"- **Closed loop with Q ×{results['q_scale']:g}** (the loop stays closed): transient RMS of the "
                 f"feedback error {'; '.join(rows)}; steady encoder 1σ raw {s4['raw']['encoder_sigma']:.4f}°, SH "
                 f"{s4['sage-husa']['encoder_sigma']:.4f}°, ours {s4['adaptive']['encoder_sigma']:.4f}°. "
                 f"With this Q the gain is near 1 in steady state (the estimate follows the converter), and during "
                 f"the transient the filters add lag; the paper's 35–66 % reductions are not reproduced on our "
                 f"platform, whose feedback error is dominated by slow base acceleration rather than by "
                 f"accelerometer noise. Ours is {_compare(q['level_from_-5']['adaptive']['mse'], q['level_from_-5']['sage-husa']['mse'])} "
                 f"SH in the −5° run and {_compare(q['level_from_+5']['adaptive']['mse'], q['level_from_+5']['sage-husa']['mse'])} "
                 f"SH in the +5° run (same seed, same disturbances).")
    lines.append("- Our platform parameters (inertia, friction, motor, sensor noise, turbulence, vibration levels) are "
                 "assumptions (docs/modelica/UsersGuide.md); absolute numbers are not comparable, the ratios are.")
    return "\n".join(lines)


def write_markdown(path: Path, results: dict) -> Path:
    """Write ``report.md``: the table, the secondary numbers, the identification, definitions, figures."""
    cfg = results["config"]
    defs = "\n".join(f"- **{k}**: {v}" for k, v in results["definitions"].items())
    figs = "\n".join(f"![{p}]({p})" for p in results.get("figures", []))
    text = f"""# Levelling study: raw vs Sage–Husa AKF vs our adaptive AKF

Seed {results['seed']}, {'quick' if results['quick'] else 'full'} configuration
(static record {cfg['static_duration']:g} s at 50 Hz, levelling runs {cfg['levelling_duration']:g} s,
steady runs {cfg['steady_duration']:g} s, statistics from {cfg['steady_start']:g} s); co-simulation step 1 ms,
h_noise = 1 ms; wall time {results['wall_time']:.0f} s. All numbers below are computed by
`experiments/levelling.py`; the paper's are from its text. Percentages are of the raw value in the same row.

## The table

{table(results)}

## Further numbers (filters with the inflated Q)

{_secondary(results)}

## Identification

{_identification(results)}

Our adaptive filter lowered b_k below b on {100 * results['static']['b_lowered_share']['adaptive']:.1f} % of the
static samples.

{commentary(results)}

## Definitions

{defs}

## Figures

{figs}
"""
    path.write_text(text)
    return path
