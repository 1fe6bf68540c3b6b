"""``make hil-emulated``: the levelling scenario against the emulator at several loop rates.

For each rate: the real-time factor, deadline misses (late telemetry, late commands), the
round-trip latency distribution, and how far the HIL run is from the FMU-only run, from
the FMU with its inputs one tick late, and from fmpy's replay of what the device applied.
Writes ``report.md``, ``results.json`` and PNG plots.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

from cosim.hil.emulated import Comparison, compare_levelling, retimed
from cosim.scenario import load_scenario

__all__ = ["run"]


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
        "rms_hil_fmu": c.rms("hil", "fmu"), "rms_delayed_fmu": c.rms("delayed", "fmu"),
        "rms_hil_delayed": c.rms("hil", "delayed"), "rms_hil_replay": c.rms("hil", "replay"),
        "max_on_time_hil_replay": float(np.abs(c.difference("hil", "replay", on_time=True)).max()),
        "explained": c.explained,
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
    for a, b in (("hil", "fmu"), ("delayed", "fmu"), ("hil", "replay")):
        t, _ = c.series("hil")
        d = c.difference(a, b)
        ax[1].plot(t[: len(d)], np.degrees(d), label=f"{a} - {b}")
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


def run(out: str | Path, *, scenario: str | Path = "experiments/scenarios/pitch_levelling.toml",
        rates: tuple[float, ...] = (1000.0, 200.0), stop_time: float | None = None, watchdog_ms: int = 1000) -> dict:
    """Run the comparison at each rate; write the report into ``out``; return the results."""
    from tqdm import tqdm

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    base = load_scenario(scenario)
    rows, lines = [], []
    for rate in tqdm(rates, desc="hil-emulated", unit="rate"):
        sc = retimed(base, 1.0 / rate)
        c = compare_levelling(sc, ("--rate", f"{rate:g}", "--watchdog", str(watchdog_ms)), stop_time=stop_time)
        row = _row(rate, c)
        row["plot"] = str(_plot(rate, c, out))
        rows.append(row)
    lines += [f"# Levelling against the emulated platform (`{scenario}`)", "",
              "Emulator on a pseudo-terminal (no baud-rate limit), scenario step = device tick, "
              f"watchdog {watchdog_ms} ms. Deadline misses: telemetry later than half a tick after its "
              "device time (outputs held, `link_late` = 1) plus commands that reached the device after "
              "the tick they were meant for. Latency: command sent → first telemetry applying it (one tick "
              "by design, plus transit and scheduling).", "",
              "| rate | steps | real-time factor | late telemetry | late commands | latency p50 / p90 / p99 / max (ms) "
              "| RMS θ HIL−FMU | FMU one tick late − FMU | HIL − replay | explained by input timing |",
              "|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        lat = r["latency_ms"]
        lines.append(
            f"| {r['rate_hz']:g} Hz | {r['steps']} | {r['real_time_factor']:.4f} | {r['late_frames']} "
            f"({100 * r['late_frames'] / r['steps']:.1f} %) | {r['late_commands']} ({100 * r['late_commands'] / r['steps']:.1f} %) "
            f"| {lat['p50']:.3f} / {lat['p90']:.3f} / {lat['p99']:.3f} / {lat['max']:.2f} "
            f"| {r['rms_hil_fmu']:.3g} rad | {r['rms_delayed_fmu']:.3g} rad | {r['rms_hil_replay']:.3g} rad "
            f"| {100 * r['explained']:.1f} % |")
    lines += ["", "Link errors: " + ", ".join(f"{r['rate_hz']:g} Hz: corrupt {r['corrupt_frames']}, dropped "
                                              f"{r['dropped_frames']}, duplicated {r['duplicated_frames']}" for r in rows),
              "", "On rows whose telemetry was on time, the HIL run equals fmpy's `simulate_fmu` replay of the inputs "
              "the device applied to within " + ", ".join(f"{r['max_on_time_hil_replay']:.2g} rad ({r['rate_hz']:g} Hz)"
                                                         for r in rows) + " (float32 on the link).", ""]
    lines += [f"![{r['rate_hz']:g} Hz]({Path(r['plot']).name})" for r in rows]
    (out / "report.md").write_text("\n".join(lines) + "\n")
    (out / "results.json").write_text(json.dumps(rows, indent=2))
    return {"rows": rows, "report": str(out / "report.md")}
