"""Figures (like the paper's Figures 4–8) and the Markdown report of :mod:`experiments.paper`."""

from __future__ import annotations

import logging
import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402
from tqdm import tqdm  # noqa: E402

from experiments import cases, run_metrics  # noqa: E402
from experiments.configs import ARMS, NOISE_SEGMENT, noise_scale  # noqa: E402
from experiments.plotting import adaptation, save, static_pair  # noqa: E402
from experiments.run_metrics import encoder_attitude  # noqa: E402

__all__ = ["figures", "write_markdown", "tables", "LABELS", "COLORS"]

log = logging.getLogger(__name__)

LABELS = {"raw": "raw (50 Hz ADC)", "sage_husa": "Sage–Husa AKF", "adaptive": "our AKF"}
COLORS = {"raw": "tab:gray", "sage_husa": "tab:blue", "adaptive": "tab:red", "truth": "k"}
TITLES = {"static": "1 static, 1σ of the 50 Hz angle", "dynamic_minus5": "2 levelling −5° → 0°, RMS (feedback − θ), first 10 s",
          "dynamic_plus5": "3 levelling +5° → 0°, RMS (feedback − θ), first 10 s",
          "steady": "4 steady precision, encoder 1σ"}
#: A closed-loop plot is clipped to this range, degrees (a diverged run leaves it).
_YLIM = 8.0




def _fig_static(out: Path, tr: dict, bench: bool, show: bool) -> list[Path]:
    avg = tr["average"]
    t_avg = avg.time + 1.0 / avg.rate
    fig, ax = plt.subplots(figsize=(9, 3.5))
    ax.plot(t_avg, avg.values, ".-", color="tab:green", lw=0.8, ms=3)
    ax.set(title=f"Figure 4: static accelerometer angle, mean per {1.0 / avg.rate:g} s", xlabel="time [s]",
           ylabel="angle [deg]")
    ax.grid(True)
    paths = [save(fig, out / "fig4_static_record.png", show)]
    fig, ax = plt.subplots(figsize=(9, 3.5))
    ax.plot(t_avg[1:], np.diff(avg.values), ".-", color="tab:purple", lw=0.8, ms=3)
    ax.set(title="Figure 5: the block means after first-order difference", xlabel="time [s]", ylabel="Δ angle [deg]")
    ax.grid(True)
    paths.append(save(fig, out / "fig5_static_difference.png", show))
    t, raw = tr["time"], tr["raw"]
    fig, (ax, zoom) = plt.subplots(2, 1, figsize=(10, 6.5))
    static_pair(ax, zoom, t, raw, tr["filters"], LABELS, COLORS, truth=None if bench else tr["truth"])
    ax.set_title("Figure 6: static accelerometer angle, raw and filtered"
                 + (f" (noise level steps every {NOISE_SEGMENT:g} s)" if bench else ""))
    ax.legend(loc="upper right", fontsize=8, ncol=3)
    zoom.set_xlim(t[0] + 50.0, t[0] + 70.0)
    zoom.set(xlabel="time [s]", title="zoom, 20 s" + (" across a noise-level change at 60 s" if bench else ""))
    paths.append(save(fig, out / "fig6_static_filters.png", show))
    return paths


def _fig_closed(out: Path, runs: dict, steady: dict, start: float, show: bool) -> list[Path]:
    fig, axes = plt.subplots(2, 1, figsize=(10, 7.5))
    for ax, (phi0, by_arm) in zip(axes, runs.items()):
        for arm, df in by_arm.items():
            ax.plot(df.index, df["controller.measurement"], color=COLORS[arm], lw=0.5, alpha=0.6,
                    label=f"{LABELS[arm]}: feedback")
            ax.plot(df.index, df["platform.theta"], color=COLORS[arm], lw=1.4, label=f"{LABELS[arm]}: true θ")
        ax.set(title=f"Figure 7({'a' if phi0 < 0 else 'b'}): levelling from {phi0:+g}° to 0°", ylabel="angle [deg]",
               ylim=(-_YLIM, _YLIM))
        ax.grid(True)
        ax.legend(fontsize=7, ncol=3)
    axes[-1].set_xlabel("time [s]")
    paths = [save(fig, out / "fig7_levelling.png", show)]
    fig, ax = plt.subplots(figsize=(10, 4))
    for arm, df in steady.items():
        ax.plot(df.index, encoder_attitude(df), color=COLORS[arm], lw=0.7, label=LABELS[arm])
    ax.axvline(start, color="k", ls=":", lw=0.8, label="statistics from here")
    ax.set(title="Figure 8: steady precision, encoder-measured frame error", xlabel="time [s]", ylabel="angle [deg]")
    lim = max(float(np.nanmax(np.abs(encoder_attitude(df)[df.index >= start]))) for df in steady.values())
    ax.set_ylim(-min(1.2 * lim, _YLIM), min(1.2 * lim, _YLIM))
    ax.grid(True)
    ax.legend(fontsize=8)
    paths.append(save(fig, out / "fig8_steady.png", show))
    return paths


def _fig_adaptation(out: Path, tr: dict, runs: dict, bench: bool, show: bool) -> Path:
    t = tr["time"]
    phi0, by_arm = next(iter(runs.items()))
    fig, axes = adaptation(t, tr["filters"], by_arm, LABELS, COLORS,
                           ("static record (offline)", f"in the loop, levelling from {phi0:+g}°"))
    if bench:
        profile = np.array([noise_scale(x) ** 2 for x in t])
        axes[0, 0].semilogy(t, profile * np.median(tr["filters"]["sage_husa"].r_hat), "k:", lw=0.8,
                            label="noise-level profile (scaled)")
    for ax in axes.flat:
        ax.grid(True)
        ax.legend(fontsize=7)
    return save(fig, out / "adaptation.png", show)


def figures(out: Path, base: dict, model: dict, static_traces: dict, seed: int, *, show: bool = False,
            progress: bool = True) -> list[Path]:
    """Every figure of the study for ``seed`` (its static traces given, its closed-loop runs re-run)."""
    cfg = cases.durations(base)
    todo = [(phi0, arm, cfg.levelling_duration) for phi0 in (-5.0, 5.0) for arm in ARMS]
    todo += [(0.0, arm, cfg.steady_duration) for arm in ARMS]
    records = {(phi0, arm): cases.levelling_record({**base, "arm": arm, "model": model}, seed, phi0_deg=phi0,
                                                   duration=duration)
               for phi0, arm, duration in tqdm(todo, desc="figures", unit="run", disable=not progress)}
    runs = {phi0: {arm: records[phi0, arm] for arm in ARMS} for phi0 in (-5.0, 5.0)}
    steady = {arm: records[0.0, arm] for arm in ARMS}
    bench = base.get("config", "bench") == "bench"
    paths = _fig_static(out, static_traces, bench, show) + _fig_closed(out, runs, steady, cfg.steady_start, show)
    paths.append(_fig_adaptation(out, static_traces, runs, bench, show))
    log.info("wrote %d figures to %s", len(paths), out)
    return paths


# --------------------------------------------------------------------------------------------- markdown

def _ci(s: dict, digits: int = 4) -> str:
    lo, hi = s["ci95"]
    if not math.isfinite(lo):
        return f"{s['mean']:.{digits}g}°"
    return f"{s['mean']:.{digits}f}° [{lo:.{digits}f}, {hi:.{digits}f}]"


def _table(summary: dict) -> str:
    lines = ["| experiment | raw | Sage–Husa AKF | our AKF | paper raw | paper SH | paper ours |", "|---|---|---|---|---|---|---|"]
    for key, title in TITLES.items():
        s = summary[key]
        cells = []
        for arm in ARMS:
            cell = _ci(s[arm])
            if s[arm].get("diverged"):
                cell += f", **{s[arm]['diverged']} of {s[arm]['n']} diverged**"
            elif "levelled" in s[arm] and s[arm]["levelled"] < s[arm]["n"]:
                cell += f", **levelled in {s[arm]['levelled']} of {s[arm]['n']}**"
            cells.append(cell)
        paper = [f"{s[arm]['paper']:.4f}°" for arm in ARMS]
        lines.append(f"| {title} | " + " | ".join(cells) + " | " + " | ".join(paper) + " |")
    return "\n".join(lines)


def _pairs(summary: dict) -> str:
    lines = ["| experiment | ours − Sage–Husa | real? | ours − raw | real? |", "|---|---|---|---|---|"]
    for key, title in TITLES.items():
        p = summary[key]["paired"]
        cells = []
        for name in ("adaptive-sage_husa", "adaptive-raw"):
            d = p[name]
            lo, hi = d["ci95"]
            cells += [f"{d['mean']:+.5f}° [{lo:+.5f}, {hi:+.5f}]",
                      ("yes, ours lower" if d["mean"] < 0 else "yes, ours higher") if d["real"] else "no (interval holds 0)"]
        lines.append(f"| {title} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def _db(value: float) -> str:
    return f"{value:.1f} dB" if math.isfinite(value) else "no phase crossover"


def _design(d: dict) -> str:
    r, f, g = d["rate_loop"], d["with_filter_lag"], d["gains"]
    t = d["targets"]
    return "\n".join([
        "| loop | asked | crossover | phase margin | gain margin |", "|---|---|---|---|---|",
        f"| rate (gyro → voltage, 1 kHz) | {t['rate_crossover_hz']:g} Hz | {r['crossover_hz']:.3g} Hz | "
        f"{r['phase_margin_deg']:.1f}° | {_db(r['gain_margin_db'])} |",
        f"| position (accelerometer via the 50 Hz converter) | {t['crossover_hz']:g} Hz, PM {t['phase_margin_deg']:g}° | "
        f"{d['crossover_hz']:.3g} Hz | {d['phase_margin_deg']:.1f}° | {_db(d['gain_margin_db'])} |",
        f"| position, raw design with the identified model's steady Kalman lag added | — | {f['crossover_hz']:.3g} Hz | "
        f"{f['phase_margin_deg']:.1f}° | {_db(f['gain_margin_db'])} |",
        "",
        _arm_designs(d),
        "",
        f"Raw arm's gains: kp_pos {g['kp_pos']:.4g} 1/s, ki_pos {g['ki_pos']:.4g} 1/s², kp_rate "
        f"{g['kp_rate']:.4g} V/(rad/s), ki_rate {g['ki_rate']:.4g} V/rad, rate limit {g['rate_limit']:g} rad/s; "
        f"linear 2 % settling time {d['settling_time_s']:.2f} s. From `python -m experiments.design` (linearized "
        "PitchAxis FMU, Coulomb friction off in the design model). The crossover is low because the accelerometer "
        "sits 0.1 m above the axis and reads the frame's angular acceleration: θ_acc ≈ θ − 0.0102 s² θ, whose "
        "gain rises above 1.6 Hz and would give a faster loop a second crossover below the converter's Nyquist "
        "frequency (design_bode.png)."])


def _arm_designs(d: dict) -> str:
    """Each arm's own position-loop design (the filtered arms' with the steady Kalman filter in series)."""
    t = d["targets"]
    lines = ["Each arm's own position loop (the gains its closed-loop runs use; a filtered arm's loop includes the "
             f"steady Kalman filter of the identified model in series with the converter, PM {t['phase_margin_deg']:g}° "
             f"at the highest crossover up to {t['crossover_hz']:g} Hz that leaves the PI at least "
             f"{d['min_pi_lag_deg']:.1f}° of lag, its zero at a fifth of the crossover):", "",
             "| arm | loop | crossover | phase margin | gain margin | kp_pos [1/s] | ki_pos [1/s²] | linear 2 % settling |",
             "|---|---|---|---|---|---|---|---|"]
    for arm, a in d["arms"].items():
        loop = "converter + steady Kalman filter" if a["filter_lag"] else "converter"
        shared = f" (shared with {', '.join(LABELS[b] for b in a['shared_with'])})" if a["shared_with"] else ""
        lines.append(f"| {LABELS[arm]} | {loop}{shared} | {a['crossover_hz']:.3g} Hz | {a['phase_margin_deg']:.1f}° | "
                     f"{_db(a['gain_margin_db'])} | {a['gains']['kp_pos']:.4g} | {a['gains']['ki_pos']:.4g} | "
                     f"{a['settling_time_s']:.3g} s |")
    return "\n".join(lines)


def _sensitivity(sens: dict, parameter: str) -> str:
    by_exp = sens[parameter]
    values = sorted({v for arms in by_exp.values() for by_v in arms.values() for v in by_v}, key=float)
    lines = ["| experiment | filter | " + " | ".join(f"{parameter} = {v}" for v in values) + " |",
             "|---|---|" + "---|" * len(values)]
    for key, arms in by_exp.items():
        for arm, by_v in arms.items():
            cells = [_ci(by_v[v], 5) + (f", {by_v[v]['diverged']} of {by_v[v]['n']} diverged" if by_v[v]["diverged"]
                                        else "") for v in values]
            lines.append(f"| {TITLES[key]} | {LABELS[arm]} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def _pos_failure(pos: dict) -> str:
    lines = ["| arm | RMS θ, 5 s before | RMS θ, 10 s after | largest |θ| after | rate-command change across the switch "
             "[rad/s] | largest change per sample before [rad/s] |", "|---|---|---|---|---|---|"]
    for arm in ARMS:
        p = pos[arm]
        lines.append(f"| {LABELS[arm]} | {_ci(p['error_before'])} | {_ci(p['error_after'])} | {_ci(p['max_after'])} | "
                     f"{p['bump']['mean']:.2e} [{p['bump']['ci95'][0]:.2e}, {p['bump']['ci95'][1]:.2e}] | "
                     f"{p['step_change']['mean']:.2e} |")
    return "\n".join(lines)


def _pct(a: float, b: float) -> str:
    return f"{100.0 * a / b:.1f} %"


def _mean(runs: pd.DataFrame, arm: str, metric: str) -> float:
    return float(runs.loc[runs["arm"] == arm, metric].mean())


def why(summary: dict, static: pd.DataFrame, closed: dict[str, pd.DataFrame]) -> str:
    """Where and why the numbers differ from the paper's (Markdown bullets); every number is computed from the runs.

    Parameters
    ----------
    summary : dict
        The study's summary (:func:`experiments.paper.run`), with its ``model``.
    static, closed : DataFrame, dict of DataFrame
        The static runs table and the closed-loop runs tables by experiment.
    """
    summary = {**summary, "model_r": cases.filter_model(summary["model"]).R}
    st = summary["static"]
    bench = summary["config"] == "bench"
    opening = ("The bench is calibrated to the paper's raw 0.0195°" if bench else
               "The paper's bench had a raw 1σ of 0.0195°; in flight")
    remains = ("the bias drift, which the ARIMA model describes as signal" if bench else
               "mostly the slow horizontal acceleration of the aircraft in turbulence, which the accelerometer "
               "cannot tell from tilt and the ARIMA model describes as signal")
    lines = [
        f"- **Static.** {opening}: over {summary['seeds']} seeds the raw 1σ is {_ci(st['raw'])}. Sage–Husa brings it "
        f"to {_pct(st['sage_husa']['mean'], st['raw']['mean'])} of raw and ours to "
        f"{_pct(st['adaptive']['mean'], st['raw']['mean'])} (paper: 29.2 % and 26.7 %). What remains after either "
        f"filter is {remains} (block means σ {static['average_sigma'].mean():.4f}° on average); how much of it a "
        f"record holds varies from seed to seed, hence the width of the filtered intervals. Runs test on the block "
        f"means: U = {st['runs_test_u']['mean']:.1f} on average (paper {st['runs_test_u']['paper']}); orders "
        f"identified by BIC: " + ", ".join(f"ARIMA{k} × {v}" for k, v in st["identified_orders"].items()) + ".",
    ]
    d = st["paired"]["adaptive-sage_husa"]
    lines.append(f"- **Ours vs Sage–Husa, static.** Paired difference {d['mean']:+.5f}° "
                 f"[{d['ci95'][0]:+.5f}, {d['ci95'][1]:+.5f}]: "
                 + ("ours is lower, and not by chance." if d["real"] and d["mean"] < 0 else
                    "ours is higher, and not by chance." if d["real"] else "no difference beyond chance.")
                 + f" Our filter lowers b_k on {100 * static['b_lowered_share'].mean():.1f} % of the samples"
                 + (" (at each noise-level step the normalised innovations leave their band)" if bench else "")
                 + f" and fades on "
                 f"{100 * static['faded_share'].mean():.2f} %; a shorter memory follows the new noise level sooner "
                 "but also makes R̂ noisier, so on a static record the two nearly coincide (Figure 6, adaptation.png).")
    lines += [_filtered_loop(summary, closed, arm) for arm in ("sage_husa", "adaptive")]
    for key in ("dynamic_minus5", "dynamic_plus5", "steady"):
        s, runs = summary[key], closed[key]
        metric = "mse" if key != "steady" else "encoder_sigma"
        what = TITLES[key][2:]
        raw, ours, sh = (_mean(runs, a, metric) for a in ("raw", "adaptive", "sage_husa"))
        text = (f"- **{what.capitalize()}**: raw {raw:.4f}°, Sage–Husa {sh:.4g}°, ours {ours:.4f}° "
                f"({_pct(ours, raw)} of raw; paper {_pct(s['adaptive']['paper'], s['raw']['paper'])}).")
        if "levelled" in s["raw"] and any(s[a]["levelled"] < s[a]["n"] for a in ARMS):
            text += " Levelled within the run: " + ", ".join(
                f"{LABELS[a]} {s[a]['levelled']} of {s[a]['n']} (final θ {s[a]['final_mean']['mean']:+.2f}°)"
                for a in ARMS) + "."
        if "faded_share" in runs and not s["adaptive"].get("diverged"):
            faded = 100 * runs.loc[runs["arm"] == "adaptive", "faded_share"].mean()
            text += f" Our fading factor acts (λ_k > 1) on {faded:.1f} % of the samples here."
            pr = s["paired"]["adaptive-raw"]
            if not pr["real"]:
                text += " Against raw the paired difference is within chance."
            elif pr["mean"] < 0:
                text += " It is below raw, beyond chance (paired difference above)."
            else:
                text += (" It stays above raw, beyond chance: between the fading episodes the gain falls back to the "
                         "model's small steady value, and the lag it adds costs more than the white noise it removes.")
                if key != "steady":
                    text += (" The raw feedback error in a levelling run is mostly the lever arm and the converter's "
                             "lag, which no filter of the accelerometer alone removes.")
        lines.append(text)
    steady_raw = _mean(closed["steady"], "raw", "encoder_sigma")
    if bench:
        why = ("once level, our frame either sticks in its bearing friction or hunts around level in the stick-slip "
               "cycle of two integrators against Coulomb friction (Figure 8), depending on the seed; the "
               "accelerometer's white noise alone moves it little. The levelling error against θ comes mostly from "
               "the accelerometer's lever arm (it reads the frame's angular acceleration) and from the 50 Hz "
               "conversion lag, not from its noise.")
    else:
        why = ("in flight the accelerometer reads the aircraft's horizontal accelerations as tilt and the frame "
               "follows the base through friction and back EMF, errors the paper's bench did not have and no filter "
               "of the accelerometer alone removes.")
    lines.append(f"- **Why the {summary['config']} numbers are not the paper's.** Our platform's parameters (inertia, "
                 "friction, motor, lever arm) are assumptions (docs/modelica/UsersGuide.md). The raw steady encoder "
                 f"error is {steady_raw:.4f}° against the paper's 0.1297°: {why}")
    return "\n".join(lines)


def _filtered_loop(summary: dict, closed: dict[str, pd.DataFrame], arm: str) -> str:
    """What the filter ``arm`` does to the loop, with the raw design and with its own (numbers from the runs)."""
    lag, own, raw = summary["design"]["with_filter_lag"], summary["design"]["arms"][arm], summary["design"]
    keys = ("dynamic_minus5", "dynamic_plus5", "steady")
    lost = [k for k in keys if summary[k][arm].get("diverged")]
    slow = [k for k in keys[:2] if summary[k][arm].get("levelled", 1) < summary[k][arm]["n"] and k not in lost]
    r_hat = pd.concat([closed[k].loc[closed[k]["arm"] == arm, "r_hat_max"] for k in keys]).median()
    at_cap = np.isclose(r_hat, 100 * summary["model_r"], rtol=1e-6)
    text = (f"- **{LABELS[arm]} in the loop.** The identified model says the signal is slow under white noise, so "
            f"its steady Kalman gain is small and the estimate lags: the raw converter's design "
            f"({raw['crossover_hz']:.2g} Hz) with that lag added has a phase margin of {lag['phase_margin_deg']:.0f}° "
            f"at {lag['crossover_hz']:.2g} Hz" + (", i.e. it is unstable. " if lag["phase_margin_deg"] < 0 else ". ")
            + f"Designed with the lag, the loop reaches PM {own['phase_margin_deg']:.0f}° at "
            f"{own['crossover_hz']:.2g} Hz (GM {_db(own['gain_margin_db'])}), "
            + (f"{raw['crossover_hz'] / own['crossover_hz']:.0f}× slower than raw" if own["crossover_hz"] < 0.9 * raw["crossover_hz"]
               else "about as fast as raw")
            + f", with a linear 2 % settling time of {own['settling_time_s']:.3g} s. ")
    if lost:
        tight = summary["sensitivity"]["r_max_relative"]["dynamic_minus5"][arm]["2"]
        text += ("Even so it loses the loop in " + ", ".join(
            f"{TITLES[k][2:]} ({summary[k][arm]['diverged']} of {summary[k][arm]['n']})" for k in lost)
            + ": stable as a linear loop, so what loses it is the adaptation. With R̂ held within 2 R, nearly a "
            f"fixed-R Kalman filter, {tight['diverged']} of {tight['n']} levelling runs diverge. ")
    else:
        tight = summary["sensitivity"]["r_max_relative"]["dynamic_minus5"][arm]["2"]
        text += ("With these gains it keeps the loop in every run (no run diverged); with R̂ held within 2 R"
                 + (", nearly the fixed-R Kalman filter the design assumed," if arm == "sage_husa" else "")
                 + f" its RMS from −5° is {_ci(tight, 4)} "
                 f"({tight['n']} seeds, sensitivity table). ")
    for k in slow:
        s = summary[k][arm]
        head = (f"{TITLES[k][2:].split(',')[0].capitalize()}: levelled in {s['levelled']} of {s['n']}, mean θ over the last 5 s "
                f"{s['final_mean']['mean']:+.2f}°, largest |θ| there {s['final_max_abs']['mean']:.2f}°")
        if abs(s["final_mean"]["mean"]) >= run_metrics.LEVELLED:
            text += (head + ": still on its way to level, as its settling time says"
                     + ("; the paper's RMS (feedback − θ) is smaller than raw's because the frame moves slowly, not "
                        "because the feedback is more precise. " if s["mean"] < summary[k]["raw"]["mean"] else ". "))
        else:
            text += head + ": it hunts around level instead of settling. "
    text += (f"Its R̂ grows with the innovations of the moving frame (median of the largest R̂ per run: {r_hat:.3g} "
             f"deg², {'at' if at_cap else 'below'} the ceiling 100 R = {100 * summary['model_r']:.3g} deg²)"
             + (", so its gain falls below the steady filter's that the design assumed and its lag exceeds the "
                "designed one" if at_cap else "") + " (adaptation.png right).")
    return text


def _setup(summary: dict) -> str:
    if summary["config"] != "bench":
        return ("**In flight.** PitchAxis and AircraftDisturbance FMUs at 1 kHz (Dryden turbulence, W20 = 7.7 m/s, "
                "and propeller vibration), the library's accelerometer; the static record holds the frame level by a "
                "stiff PID on the true attitude (a fixture standing in for the paper's fixed frame).")
    acc, levels = summary["bench_accelerometer"], ", ".join(f"{v:.2f}" for v in summary["noise_profile"]["levels"])
    return (f"**The bench.** No aircraft (base fixed), PitchAxis FMU at 1 kHz, the accelerometer set with FMU "
            f"parameters to `acc.N` = {acc['acc.N']:.3g} m/s²/√Hz and `acc.K_b` = {acc['acc.K_b']:.3g} m/s²/√s (raw "
            f"static 1σ 0.0195° of which 0.0050° drift; the Model 4001A data sheet was not available to us), its "
            f"white noise multiplied in turn by {levels} (each for {summary['noise_profile']['segment_s']:g} s, mean "
            f"square 1) by scheduled events on the master's noise block.")


def tables(summary: dict) -> dict[str, str]:
    """The report's tables (Markdown) from ``summary.json`` alone, by name.

    ``table`` (the experiments beside the paper's), ``pairs`` (paired differences), ``design`` (the
    loop design, per arm), ``sensitivity_b`` and ``sensitivity_r_max`` (both filters), ``pos_failure``.
    """
    return {"table": _table(summary), "pairs": _pairs(summary), "design": _design(summary["design"]),
            "sensitivity_b": _sensitivity(summary["sensitivity"], "b"),
            "sensitivity_r_max": _sensitivity(summary["sensitivity"], "r_max_relative"),
            "pos_failure": _pos_failure(summary["pos_failure"])}


def write_markdown(path: Path, summary: dict) -> Path:
    """Write ``report.md`` from ``summary`` (with its ``why``, :func:`why`): tables, the why, the figures."""
    cfg = summary["durations"]
    defs = "\n".join(f"- **{k}**: {v}" for k, v in run_metrics.DEFINITIONS.items())
    figs = "\n".join(f"![{p}]({p})" for p in summary["figures"])
    tab = tables(summary)
    title = "on the paper's bench" if summary["config"] == "bench" else "in flight"
    text = f"""# The paper's experiments {title}: raw vs Sage–Husa vs ours

Configuration `{summary['config']}`, {summary['seeds']} seeds (0…{summary['seeds'] - 1}); static records
{cfg['static_duration']:g} s at 50 Hz (block means per {cfg['average']:g} s), levelling runs
{cfg['levelling_duration']:g} s, steady runs {cfg['steady_duration']:g} s (statistics from {cfg['steady_start']:g} s);
wall time {summary['wall_time']:.0f} s (runs already in the sweep tables under `sweeps/` from an earlier run
in this folder are not repeated). Every number is computed by `experiments/paper.py` from the runs
tables `runs_*.csv` next to this file; the paper's are from its text. Cells: mean over the seeds and the
95 % Student-t interval of the mean.

{_setup(summary)} The closed-loop runs use the filter model of seed 0's static record for both filters,
and the nested-loop controller with each arm's designed gains (section Loop design: the filtered arms'
position loop is designed with the filter's steady lag, so it is slower).

## The table

{tab['table']}

## Paired differences (the arms of a seed share its noise)

{tab['pairs']}

## Loop design

{tab['design']}

## A fair baseline: sensitivity to b and to the R̂ ceiling (both filters, same model)

Forgetting factor b (R̂ ceiling 100 R; the static rows filter every seed's record again, the levelling
rows are the first {summary['sensitivity']['b']['dynamic_minus5']['adaptive']['0.97']['n']} seeds):

{tab['sensitivity_b']}

R̂ ceiling R_max / R (b = 0.97); at 2 the Sage–Husa filter is nearly the fixed-R Kalman filter of the model:

{tab['sensitivity_r_max']}

## POS failure (beyond the paper)

POS mode (the POS attitude closes the position loop) until the POS fails at {summary['pos_failure']['at_s']:g} s; a scenario
event switches the controller to levelling through each arm, with bumpless transfer (the position
integrator keeps the rate command):

{tab['pos_failure']}

## Where and why

{summary['why']}

## Definitions

{defs}

## Figures

{figs}
"""
    path.write_text(text)
    return path
