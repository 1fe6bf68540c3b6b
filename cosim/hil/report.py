"""``make hil-emulated``: the levelling scenario against the emulator at several loop rates.

For each rate: the real-time factor, deadline misses (late telemetry, late commands), the
round-trip latency distribution, and how far the HIL run is from the FMU-only run, from
the FMU with its inputs one tick late, and from fmpy's replay of what the device applied.
Writes ``report.md``, ``results.json`` and PNG plots.
"""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any

import numpy as np

from cosim.errors import SlaveError
from cosim.hil.emulated import Comparison, compare_levelling, retimed
from cosim.scenario import load_scenario

__all__ = ["run", "readme_block"]


def _row(rate: float, c: Comparison) -> dict[str, Any]:
    s = c.statistics
    link = s["per_slave"]["platform"]
    lat = c.latencies_ms
    steps = s["steps"]
    return {
        "rate_hz": rate, "steps": steps, "real_time_factor": s["real_time_factor"],
        "late_frames": link["late_frames"], "late_commands": link["late_commands"],
        "deadline_misses": link["late_frames"] + link["late_commands"],
        "corrupt_frames": link["corrupt_frames"], "dropped_frames": link["dropped_frames"],
        "duplicated_frames": link["duplicated_frames"],
        "latency_ms": {f"p{p}": float(np.percentile(lat, p)) for p in (1, 50, 90, 99)} | {"max": float(lat.max())},
        "rms_hil_fmu": c.rms("hil", "fmu"), "rms_replay_fmu": c.rms("replay", "fmu"),
        "rms_delayed_fmu": c.rms("delayed", "fmu"), "rms_late_hil_replay": c.rms("hil", "replay", rows="late"),
        "max_on_time_hil_replay": float(np.abs(c.difference("hil", "replay", rows="on_time")).max()),
    }


def _plot(rate: float, c: Comparison, out: Path) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(3, 1, figsize=(9, 9))
    for run, style in (("fmu", "-"), ("delayed", "--"), ("hil", ":")):
        t, y = c.series(run)
        ax[0].plot(t, np.degrees(y), style, label=run)
    ax[0].set_ylabel("theta [deg]")
    ax[0].legend()
    ax[0].set_title(f"pitch levelling at {rate:g} Hz: FMU, FMU with inputs one tick late, emulated HIL")
    for a, b in (("hil", "fmu"), ("replay", "fmu"), ("delayed", "fmu"), ("hil", "replay")):
        t, _ = c.series("hil")
        d = c.difference(a, b)
        ax[1].plot(t[: len(d)], np.degrees(d), label=f"{a} - {b}".replace("replay", "device"))
    ax[1].set_ylabel("difference [deg]")
    ax[1].set_xlabel("time [s]")
    ax[1].legend()
    ax[2].hist(c.latencies_ms, bins=100, log=True)
    ax[2].set_xlabel("round-trip latency: command sent -> first telemetry applying it [ms]")
    fig.tight_layout()
    path = out / f"levelling_{rate:g}hz.png"
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def _spread(rows: list[dict], key: str, sub: str | None = None) -> tuple[float, float, float]:
    """Median, min and max of a row value over the repeats (runs where it is NaN left out)."""
    v = np.array([r[key][sub] if sub else r[key] for r in rows], float)
    v = v[~np.isnan(v)]
    return (float(np.median(v)), float(v.min()), float(v.max())) if v.size else (np.nan,) * 3


def _fmt(spread: tuple[float, float, float], f: str = ".3g", scale: float = 1.0) -> str:
    if np.isnan(spread[0]):
        return "none"
    m, lo, hi = (scale * x for x in spread)
    return f"{m:{f}} ({lo:{f}}–{hi:{f}})"


def _cells(rows: list[dict]) -> dict[str, str]:
    """A rate's figures over its repeats, each as ``median (min–max)``: what the report, the summary
    and the README print (late frames and commands in % of the steps)."""
    pct = 100 / rows[0]["steps"]
    return {"rtf": _fmt(_spread(rows, "real_time_factor"), ".4f"), "late": _fmt(_spread(rows, "late_frames"), ".1f", pct),
            "cmds": _fmt(_spread(rows, "late_commands"), ".1f", pct), "p50": _fmt(_spread(rows, "latency_ms", "p50"), ".3f"),
            "p99": _fmt(_spread(rows, "latency_ms", "p99"), ".2f"), "max": _fmt(_spread(rows, "latency_ms", "max"), ".1f"),
            **{k: _fmt(_spread(rows, k)) for k in ("rms_hil_fmu", "rms_replay_fmu", "rms_delayed_fmu", "rms_late_hil_replay")}}


def run(out: str | Path, *, scenario: str | Path = "experiments/scenarios/pitch_levelling.toml",
        rates: tuple[float, ...] = (1000.0, 200.0), repeats: int = 3, stop_time: float | None = None,
        watchdog_ms: int = 1000) -> dict:
    """Run the comparison ``repeats`` times at each rate; write the report into ``out``; return the results."""
    from tqdm import tqdm

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    base = load_scenario(scenario)
    by_rate: dict[float, list[dict]] = {}
    failed: list[str] = []
    with tqdm(total=len(rates) * repeats, desc="hil-emulated", unit="run") as bar:
        for rate in rates:
            sc = retimed(base, 1.0 / rate)
            for i in range(repeats):
                load0 = os.getloadavg()[0]
                try:
                    c = compare_levelling(sc, ("--rate", f"{rate:g}", "--watchdog", str(watchdog_ms)), stop_time=stop_time)
                except SlaveError as exc:  # a run the link stopped is a result too: reported, not hidden
                    failed.append(f"{rate:g} Hz, run {i + 1}: {exc} (load {load0:.1f}→{os.getloadavg()[0]:.1f})")
                    bar.update(1)
                    continue
                row = _row(rate, c)
                row["load_average"] = (load0, os.getloadavg()[0])  # 1-min load before and after: the machine is shared
                if rate not in by_rate:
                    row["plot"] = str(_plot(rate, c, out))
                by_rate.setdefault(rate, []).append(row)
                bar.update(1)
    lines = [f"# Levelling against the emulated platform (`{scenario}`)", "",
             f"Emulator on a pseudo-terminal (no baud-rate limit), scenario step = device tick, watchdog "
             f"{watchdog_ms} ms, link timeout 2 s; {repeats} runs per rate, median (min–max). Deadline misses: telemetry later than "
             "half a step after its device time (outputs held, `link_late` = 1) and commands that reached the "
             "device after the tick they were meant for. Latency: command sent → first telemetry applying it "
             "(one tick by design, plus transit and scheduling; commands overtaken by a newer one before any "
             "tick have none). RMS of θ over the run, in rad: the host's record of the HIL run − the FMU-only run; "
             "the device's own trajectory (fmpy's replay of the inputs it applied) − the FMU-only run, the effect of "
             "the latency it actually had; the FMU with its inputs one tick late − the FMU-only run, the latency "
             "by design alone; and on the rows with late telemetry the host's record − the device's trajectory "
             "(held samples; on the other rows the two are equal, see below; \"none\": no recorded row was late).", "",
             "| rate | steps | real-time factor | late telemetry % | late commands % | latency p50 ms | latency p99 ms "
             "| latency max ms | HIL − FMU | device − FMU | one tick late − FMU | HIL − device, late rows |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    summary = []
    for rate, rows in by_rate.items():
        f = _cells(rows)
        lines.append(
            f"| {rate:g} Hz | {rows[0]['steps']} | {f['rtf']} | {f['late']} | {f['cmds']} | {f['p50']} | {f['p99']} | {f['max']} "
            f"| {f['rms_hil_fmu']} | {f['rms_replay_fmu']} | {f['rms_delayed_fmu']} | {f['rms_late_hil_replay']} |")
        summary.append(f"{rate:g} Hz: real-time factor {f['rtf']}, deadline misses {f['late']} % late telemetry + "
                       f"{f['cmds']} % late commands, latency p50 {f['p50']} ms, p99 {f['p99']} ms; RMS θ HIL − FMU "
                       f"{f['rms_hil_fmu']} rad, of which the device's trajectory {f['rms_replay_fmu']} rad (its latency), "
                       f"the one-tick design latency alone {f['rms_delayed_fmu']} rad")
    errors = [f"{r['rate_hz']:g} Hz: corrupt {r['corrupt_frames']}, dropped {r['dropped_frames']}, "
              f"duplicated {r['duplicated_frames']} (load {r['load_average'][0]:.1f}→{r['load_average'][1]:.1f})"
              for rows in by_rate.values() for r in rows]
    worst = max(r["max_on_time_hil_replay"] for rows in by_rate.values() for r in rows)
    lines += ["", f"Link errors per run, with the 1-minute load average on {os.cpu_count()} cores before→after: "
              + "; ".join(errors) + ". Frames are dropped (by the emulator: its transmit buffer is full) "
              "only when the host stalls for a long time.", "",
              f"On rows whose telemetry was on time, the host's record equals the device's trajectory (the replay) to "
              f"within {worst:.2g} rad in every run (float32 on the link): all the difference from the FMU-only run is "
              "the latency.", ""]
    if failed:
        lines += ["Runs stopped by the link (not in the table): " + "; ".join(failed), ""]
    lines += [f"![{rate:g} Hz]({Path(rows[0]['plot']).name})" for rate, rows in by_rate.items()]
    (out / "report.md").write_text("\n".join(lines) + "\n")
    (out / "results.json").write_text(json.dumps({"runs": {str(k): v for k, v in by_rate.items()}, "failed": failed}, indent=2))
    summary += [f"stopped by the link: {f}" for f in failed]
    return {"runs": by_rate, "failed": failed, "report": str(out / "report.md"), "summary": summary,
            "max_on_time_hil_replay": worst, "repeats": repeats}


def readme_block(result: dict) -> str:
    """The README's HIL figures from :func:`run`'s result: the table and what the latency explains."""
    by_rate = result["runs"]
    loads = [x for rows in by_rate.values() for r in rows for x in r["load_average"]]
    lines = [f"Measured with the emulator ({result['repeats']} runs per rate on the {os.cpu_count()}-core machine at "
             f"1-minute load average {min(loads):.1f}–{max(loads):.1f}, median (min–max); RMS of θ in rad):", "",
             "| rate | real-time factor | late telemetry % | late commands % | latency p50 ms | latency p99 ms "
             "| HIL − FMU | device − FMU | one tick late − FMU |", "|---|---|---|---|---|---|---|---|---|"]
    design, late = [], []
    for rate, rows in by_rate.items():
        pct, f = 100 / rows[0]["steps"], _cells(rows)
        lines.append(f"| {rate:g} Hz | {f['rtf']} | {f['late']} | {f['cmds']} | {f['p50']} | {f['p99']} "
                     f"| {f['rms_hil_fmu']} | {f['rms_replay_fmu']} | {f['rms_delayed_fmu']} |")
        design.append(f"{_spread(rows, 'rms_delayed_fmu')[0]:.3g} rad at {rate:g} Hz")
        late.append(f"{_spread(rows, 'late_commands')[0] * pct:.1f} % of the commands at {rate:g} Hz")
    lines += ["", f"Where telemetry was on time the host's record equals the device's trajectory to within "
              f"{result['max_on_time_hil_replay']:.2g} rad; the latency by design accounts for {' and '.join(design)}; "
              f"late commands here: {', '.join(late)}."]
    return "\n".join(lines)
