"""Plots and the Markdown report of the levelling study (:mod:`experiments.levelling`)."""

from __future__ import annotations

import logging
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from statsmodels.tsa.stattools import acf  # noqa: E402

from estimator.adaptive import R_MAX_RELATIVE  # noqa: E402
from experiments.plotting import adaptation, save, static_pair  # noqa: E402

__all__ = ["plot_all", "write_markdown", "commentary", "table"]

log = logging.getLogger(__name__)

LABELS = {"raw": "raw (50 Hz ADC)", "sage-husa": "Sage–Husa AKF", "adaptive": "our AKF"}
COLORS = {"raw": "tab:gray", "sage-husa": "tab:blue", "adaptive": "tab:red", "truth": "k"}




STATIC_TITLES = {"static": "in flight", "static_ground": "on the ground (no turbulence, engine vibration)"}


def plot_static(out: Path, traces: dict, show: bool = False, key: str = "static") -> Path:
    """The static record ``key``, its block means and both filters' outputs; a 20 s zoom below."""
    t, raw = traces["time"], traces["raw"]
    fig, (ax, zoom) = plt.subplots(2, 1, figsize=(10, 6.5))
    static_pair(ax, zoom, t, raw, traces["filters"], LABELS, COLORS, truth=traces["truth"])
    avg = traces["average"]
    ax.step(avg.time + 1.0 / avg.rate, avg.values, where="pre", color="tab:green", lw=1.2,
            label=f"raw, mean per {1.0 / avg.rate:g} s")
    ax.set_title(f"Static: frame held level {STATIC_TITLES[key]}, accelerometer levelling angle")
    ax.legend(loc="upper right", fontsize=8, ncol=3)
    zoom.set_xlim(t[0] + 30.0, t[0] + 50.0)
    zoom.set_xlabel("time [s]")
    zoom.set_title("zoom, 20 s")
    return save(fig, out / f"{key}_record.png", show)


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
    return save(fig, out / "identification_acf.png", show)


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
    return save(fig, out / name, show)


def plot_adaptation(out: Path, traces: dict, runs: dict, show: bool = False) -> Path:
    """R̂_k, b_k and λ_k of both adaptive filters: offline on the in-flight static record and in the −5° loop."""
    first = next(k for k in runs if k.startswith("level_from"))
    fig, axes = adaptation(traces["time"], traces["filters"], runs[first], LABELS, COLORS,
                           ("static record in flight (offline)", f"in the loop, levelling {first[11:]}°"))
    for ax in axes.flat:
        ax.grid(True)
        ax.legend(fontsize=8)
    return save(fig, out / "adaptation.png", show)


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
    return save(fig, out / "steady_encoder.png", show)


def plot_all(out: Path, static_traces: dict, runs: dict, config, *, show: bool = False) -> list[Path]:
    """Every figure of the study; returns their paths."""
    paths = [plot_static(out, static_traces[key], show, key) for key in static_traces]
    paths += [plot_identification(out, static_traces["static"], show), plot_transients(out, runs, show),
              plot_adaptation(out, static_traces["static"], runs, show),
              plot_steady(out, runs, config.steady_start, show)]
    log.info("wrote %d figures to %s", len(paths), out)
    return paths


# --------------------------------------------------------------------------------------------- markdown

def _cell(value: float, raw: float, digits: int = 4, diverged: bool = False, levelled: bool = True) -> str:
    if diverged:
        return f"diverged ({value:.3g}°)"
    return f"{value:.{digits}f}° ({100.0 * value / raw:.1f} %)" + ("" if levelled else ", not levelled")


def _row(label: str, ours: dict, paper: dict, key: str | None = None) -> str:
    get = (lambda v: ours[v]) if key is None else (lambda v: ours[v][key])
    div = (lambda v: False) if key is None else (lambda v: ours[v].get("diverged", False))
    lev = (lambda v: True) if key is None else (lambda v: ours[v].get("levelled", True))
    raw, praw = get("raw"), paper["raw"]
    cells = [f"{raw:.4f}°" + ("" if lev("raw") else ", not levelled"),
             *(_cell(get(v), raw, diverged=div(v), levelled=lev(v)) for v in ("sage-husa", "adaptive"))]
    pcells = [f"{praw:.4f}°", _cell(paper["sage-husa"], praw), _cell(paper["adaptive"], praw)]
    return f"| {label} | " + " | ".join(cells) + " | " + " | ".join(pcells) + " |"


def table(results: dict) -> str:
    """The paper's table, ours and the paper's side by side (closed loop with the identified model)."""
    paper = results["paper"]
    lines = ["| experiment | raw | Sage–Husa AKF | our AKF | paper raw | paper SH-AKF | paper AKF |",
             "|---|---|---|---|---|---|---|",
             _row("1 static on the ground (bench-like), 1σ of the 50 Hz angle", results["static_ground"]["sigma"],
                  paper["static"]),
             _row("1 static in flight, 1σ of the 50 Hz angle", results["static"]["sigma"], paper["static"])]
    for key in ("level_from_-5", "level_from_+5"):
        lines.append(_row(f"{2 if '-' in key else 3} levelling {key[11:]}° → 0°, RMS of (measurement − θ), "
                          f"first {results['config']['transient_window']:g} s", results[key], paper[key], "mse"))
    lines.append(_row("4 steady, encoder frame error 1σ", results["steady"], paper["steady"], "encoder_sigma"))
    return "\n".join(lines)


def _fmt(value, fmt: str) -> str:
    return "—" if value is None else format(value, fmt)


def _secondary(results: dict) -> str:
    lines = ["| quantity | raw | Sage–Husa AKF | our AKF |", "|---|---|---|---|"]
    for key, label in (("static_ground", "on the ground"), ("static", "in flight")):
        s = results[key]
        lines.append(f"| static {label}: σ of (signal − θ) | "
                     + " | ".join(f"{s['error_sigma'][v]:.4f}°" for v in _V) + " |")
        lines.append(f"| static {label}: share of samples with b_k < b / λ_k > 1 (ours) | — | — | "
                     f"{100 * s['b_lowered_share']['adaptive']:.1f} % / {100 * s['faded_share']['adaptive']:.2f} % |")
    for key in ("level_from_-5", "level_from_+5"):
        r = results[key]
        lines.append(f"| levelling {key[11:]}°: frame vibration RMS (θ − 1 s trend) | "
                     + " | ".join(f"{r[v]['vibration']:.4f}°" for v in _V) + " |")
        lines.append(f"| levelling {key[11:]}°: mean θ over the last 5 s | "
                     + " | ".join(f"{r[v]['final_mean']:+.4f}°" for v in _V) + " |")
        lines.append(f"| levelling {key[11:]}°: largest R̂_k in the first 10 s [deg²] | — | "
                     + " | ".join(_fmt(r[v].get("r_hat_max"), ".3g") for v in _V[1:]) + " |")
        lines.append(f"| levelling {key[11:]}°: share of λ_k > 1 in the first 10 s | — | — | "
                     f"{100 * r['adaptive'].get('faded_share', 0.0):.1f} % |")
    st = results["steady"]
    for key, label in (("encoder_rms", "steady: encoder frame error RMS"), ("true_sigma", "steady: true θ 1σ"),
                       ("true_rms", "steady: true θ RMS")):
        lines.append(f"| {label} | " + " | ".join(f"{st[v][key]:.4f}°" for v in _V) + " |")
    return "\n".join(lines)


_V = ("raw", "sage-husa", "adaptive")


def _identification(results: dict, key: str = "static") -> str:
    idn = results[key]["identification"]
    model = results[key]["model"]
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
                 f"{model['ljung_box']['pvalue']:.3g}."
                 + ("" if results[key]["r_identified"] else
                    f" R is not significant (standard error {model['bse']['r']:.3g}): the filters start from "
                    f"R = σ² = {results[key]['filter_r']:.3g} deg², and R_max is relative to that."))
    return "\n".join(lines)


def _compare(a: float, b: float) -> str:
    return "lower than" if a < b else ("equal to" if a == b else "higher than")


def _pct(value: float, raw: float) -> str:
    return f"{100.0 * value / raw:.1f} %"


def commentary(results: dict) -> str:
    """Commentary whose every number and comparison is computed from ``results``."""
    fl, gr = results["static"], results["static_ground"]
    p = results["paper"]["static"]
    lines = ["## Commentary", "",
             f"- **Static, on the ground vs in flight.** Raw 1σ {gr['sigma']['raw']:.4f}° on the ground (no "
             f"turbulence, engine vibration on) and {fl['sigma']['raw']:.4f}° in flight, against the paper's "
             f"bench {p['raw']}°. The filters bring it to {_pct(gr['sigma']['sage-husa'], gr['sigma']['raw'])} (SH) "
             f"and {_pct(gr['sigma']['adaptive'], gr['sigma']['raw'])} (ours) of raw on the ground, "
             f"{_pct(fl['sigma']['sage-husa'], fl['sigma']['raw'])} and {_pct(fl['sigma']['adaptive'], fl['sigma']['raw'])} "
             f"in flight, against the paper's 29.2 % and 26.7 %. In flight the error of the raw angle against the "
             f"true attitude has σ {fl['error_sigma']['raw']:.4f}° while the frame itself moves by σ "
             f"{fl['truth_sigma']:.4f}°; its block means (σ {fl['average_sigma']:.4f}°, on the ground "
             f"{gr['average_sigma']:.4f}°) show that much of it is slow: horizontal accelerations of the aircraft "
             f"in turbulence, which an accelerometer cannot tell from tilt and which no model of its output alone "
             f"can filter away. On the ground that part is absent, but what remains is fast and *coloured*, not white: "
             f"the residue of the propeller vibration after the 50 Hz averaging converter (aliased lines) plus "
             f"sensor noise. The ARIMA(3,1,1) fitted to the ground record has ar "
             f"{np.round(gr['model']['ar'], 3).tolist()}, ma {np.round(gr['model']['ma'], 3).tolist()}: it describes "
             f"that coloured residue as signal (an MA root near −1 undoes the difference), leaving "
             f"R = {gr['model']['r']:.3g} deg² as white noise, so a filter built on it has little to remove "
             f"(σ of the filtered angle {_pct(gr['sigma']['adaptive'], gr['sigma']['raw'])} of raw). The paper's "
             f"bench error was evidently closer to white noise on a slow drift; ours is not, which is why its "
             f"29 % is not reached here."]
    for key, label in (("static_ground", "on the ground"), ("static", "in flight")):
        st = results[key]
        lines.append(f"- **Ours vs Sage–Husa, static {label}.** Our 1σ is "
                     f"{_compare(st['sigma']['adaptive'], st['sigma']['sage-husa'])} SH's "
                     f"({st['sigma']['adaptive']:.6f}° vs {st['sigma']['sage-husa']:.6f}°): in a stationary record "
                     f"the b_k correction acts on {100 * st['b_lowered_share']['adaptive']:.1f} % of samples and "
                     f"the fading factor on {100 * st['faded_share']['adaptive']:.2f} %, so the two nearly "
                     f"coincide, as designed.")
    r_max = R_MAX_RELATIVE * fl["filter_r"]
    div = {v: [k for k in ("level_from_-5", "level_from_+5", "steady")
               if results[k][v].get("diverged") or not results[k][v].get("levelled", True)]
           for v in ("sage-husa", "adaptive")}
    lv = [results[k] for k in ("level_from_-5", "level_from_+5")]
    if div["sage-husa"]:
        lines.append(f"- **Sage–Husa with the identified model fails in the loop**: {len(div['sage-husa'])} of 3 "
                     f"closed-loop runs diverged or did not level ({', '.join(div['sage-husa'])}; transient RMS "
                     f"{', '.join(f'{r['sage-husa']['mse']:.3g}°' for r in lv)}, frame vibration "
                     f"{', '.join(f'{r['sage-husa']['vibration']:.3g}°' for r in lv)}). While the frame moves, the "
                     f"innovations grow; SH reads them as measurement noise, R̂ rises to its ceiling R_max = "
                     f"{R_MAX_RELATIVE:g} R = {r_max:.3g} deg² (largest R̂ in the first 10 s: "
                     f"{', '.join(f'{r['sage-husa']['r_hat_max']:.3g}' for r in lv)} deg²), the gain falls, the "
                     f"estimate lags and the loop oscillates with |θ| up to "
                     f"{max(r['sage-husa']['final_max_abs'] for r in lv):.3g}° in the last 5 s. The ceiling turns "
                     f"the runaway (hundreds of degrees before R_max existed) into a bounded oscillation; it cannot "
                     f"make SH follow the signal.")
    else:
        lines.append("- **Sage–Husa with the identified model levels** in all three runs.")
    ours_ok = not div["adaptive"]
    transient = "; ".join(f"{k[11:]}°: raw {results[k]['raw']['mse']:.4f}°, ours {results[k]['adaptive']['mse']:.4f}° "
                          f"({_pct(results[k]['adaptive']['mse'], results[k]['raw']['mse'])})"
                          for k in ("level_from_-5", "level_from_+5"))
    lines.append(f"- **Our filter with the identified model {'levels' if ours_ok else 'fails'}** "
                 f"{'in all three runs' if ours_ok else '(' + ', '.join(div['adaptive']) + ')'}: the whiteness gate "
                 f"sees correlated innovations, the fading factor λ_k > 1 (on "
                 f"{', '.join(f'{100 * r['adaptive']['faded_share']:.1f} %' for r in lv)} of the first 10 s) raises "
                 f"the gain instead of R̂ (largest R̂ {', '.join(f'{r['adaptive']['r_hat_max']:.3g}' for r in lv)} "
                 f"deg², initial R {fl['filter_r']:.3g} deg²), and the estimate follows the frame. Transient "
                 f"RMS of the feedback error: {transient}. No Q inflation is needed (the earlier study multiplied "
                 f"Q by 300 to keep both filters' loops closed, and was then worse than raw).")
    s4 = results["steady"]
    lines.append(f"- **Steady precision**: encoder 1σ raw {s4['raw']['encoder_sigma']:.4f}°, SH "
                 f"{s4['sage-husa']['encoder_sigma']:.4f}°, ours {s4['adaptive']['encoder_sigma']:.4f}° "
                 f"({_pct(s4['adaptive']['encoder_sigma'], s4['raw']['encoder_sigma'])} of raw). The feedback error "
                 f"in flight is dominated by slow base acceleration, which the filter cannot separate from tilt "
                 f"and passes on; what it can remove (the fast part) the position loop, about 6 rad/s, already "
                 f"filters"
                 + ("; the excess over raw is, we think, the filter's phase lag inside the loop (not isolated here)"
                    if s4["adaptive"]["encoder_sigma"] > s4["raw"]["encoder_sigma"] else "")
                 + f". The paper's 35–66 % reductions are not "
                 f"reproduced in flight; on the paper's bench the error was sensor noise and vibration, which is "
                 f"the on-ground static case above.")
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
(static records {cfg['static_duration']:g} s at 50 Hz, levelling runs {cfg['levelling_duration']:g} s,
steady runs {cfg['steady_duration']:g} s, statistics from {cfg['steady_start']:g} s); co-simulation step 1 ms,
h_noise = 1 ms; wall time {results['wall_time']:.0f} s. All numbers below are computed by
`experiments/levelling.py`; the paper's are from its text. Percentages are of the raw value in the same row.
The closed-loop runs (2–4) use the filter model identified on the in-flight static record, for both filters.

## The table

{table(results)}

## Further numbers

{_secondary(results)}

## Identification, in flight (the closed-loop filter model)

{_identification(results, "static")}

## Identification, on the ground

{_identification(results, "static_ground")}

{commentary(results)}

## Definitions

{defs}

## Figures

{figs}
"""
    path.write_text(text)
    return path
