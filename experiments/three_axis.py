"""ThreeAxisPlatform levelling roll and pitch in flight, under turbulence of increasing severity.

Run as ``python -m experiments.three_axis --out DIR [--seeds N] [--duration S] [--workers N] [--docs DOC]``
or call :func:`run` (``--docs`` rewrites the ``<!-- paper:three-axis -->`` section of DOC). Each case: AircraftDisturbance (Dryden turbulence at wind ``W20``, propeller
vibration) drives the ThreeAxisPlatform FMU at 1 kHz; the accelerometer on the pitch frame gives
roll and pitch (:class:`experiments.blocks.LevellingAngles`), each through its 50 Hz converter into
a nested-loop controller (:class:`cosim.blocks.nested.NestedLoopController`) on that gimbal; the
azimuth gimbal holds its rate (manual mode, zero command). The frame starts tilted by
:data:`START_DEG` in roll and pitch. Gains: :func:`axis_gains`, the loop design of
:mod:`experiments.design` on the ThreeAxisPlatform FMU's own linearization of each axis. Raw
accelerometer feedback only: the filter models are identified on the pitch axis' bench record.
"""

from __future__ import annotations

import argparse
import functools
import logging
import math
import sys
import time
from pathlib import Path

import control
import numpy as np

from experiments import design, run_metrics
from experiments.configs import SAMPLE_RATE, load_base_scenario
from experiments.errors import StudyError
from experiments.montecarlo import cluster, interval, run_cases
from experiments.runner import run_cli, simulate, write_json

__all__ = ["THREE_AXIS", "SEVERITY", "START_DEG", "axis_gains", "scenario", "turbulence_case", "run", "tables", "reading",
           "docs_section", "main"]

log = logging.getLogger(__name__)

THREE_AXIS = design.PITCH_AXIS.parent / "ThreeAxisPlatform.fmu"
AIRCRAFT = design.PITCH_AXIS.parent / "AircraftDisturbance.fmu"
#: Wind at 20 ft, m/s (MIL-F-8785C low altitude): calm, light, moderate, severe turbulence.
SEVERITY = {"calm": 0.0, "light": 7.7, "moderate": 15.4, "severe": 23.1}
#: Initial roll and pitch gimbal angles, degrees.
START_DEG = 3.0
#: The statistics window starts here, s (after the levelling transient).
SETTLED = 10.0
_G = 9.80665
_AXES = {"roll": ("u_roll", "w_gyro[1]", "f[2]", -1.0 / _G, "roll"),
         "pitch": ("u_pitch", "w_gyro[2]", "f[1]", 1.0 / _G, "pitch")}
#: Aircraft output -> platform input; the platform takes the base angular acceleration as der() of its rate input.
_BASE = {**{n: n for n in ("phi_b", "theta_b", "psi_b", "p_b", "q_b", "r_b", "ax_b", "ay_b", "az_b")},
         **{f"d{n}": f"der({n})" for n in ("p_b", "q_b", "r_b")}}


@functools.lru_cache(maxsize=2)
def axis_gains(axis: str) -> dict:
    """Controller gains of ``axis`` ("roll" or "pitch"): the design's targets on that axis' linearization.

    The accelerometer's force ``f[2]`` (roll) or ``f[1]`` (pitch) over ∓g is the small-angle
    accelerometer angle; Coulomb friction is off in the design model, as for the PitchAxis.
    """
    u, gyro, force, scale, angle = _AXES[axis]
    from fmpy import read_model_description

    md = read_model_description(str(THREE_AXIS))
    states = [d.variable.derivative.name for d in md.derivatives if "b_rw" not in d.variable.derivative.name]
    friction = {f"bearing{a}.{k}": 0.0 for a in ("Roll", "Pitch", "Azimuth") for k in ("tau_c", "tau_s")}
    p = design.linearize(THREE_AXIS, parameters=friction, states=states, inputs=(u,), outputs=(gyro, force, angle))
    C = p.C.copy()
    C[1] *= scale
    plant = control.ss(p.A, p.B, C, p.D * np.array([[1.0], [scale], [1.0]]))
    d, _ = design.design(plant=plant)
    return {**{k: float(v) for k, v in d.gains().items()}, "crossover_hz": float(d.crossover_hz),
            "phase_margin_deg": float(d.phase_margin_deg), "gain_margin_db": float(d.gain_margin_db)}


def scenario(w20: float, *, duration: float) -> dict:
    """The ThreeAxisPlatform + AircraftDisturbance scenario at turbulence ``w20`` (m/s), frame tilted by :data:`START_DEG`."""
    base = load_base_scenario()
    noise = {"block": "cosim.blocks.noise.WhiteNoise"}
    names = [f"{n}[{i}]" for n in ("n_acc", "n_accb", "n_gyro", "n_enc", "n_pos") for i in (1, 2, 3)]
    sc = {"title": "ThreeAxisPlatform levelling in turbulence", "experiment": dict(base["experiment"]),
          "slaves": {"aircraft": {**base["slaves"]["aircraft"], "parameters": {"h_noise": 1e-3, "W20": float(w20)}},
                     "turbulence": base["slaves"]["turbulence"],
                     "platform": {"fmu": str(THREE_AXIS), "interface": "cs",
                                  "parameters": {"h_noise": 1e-3, "roll0": math.radians(START_DEG),
                                                 "pitch0": math.radians(START_DEG)}},
                     "sensor_noise": {**noise, "parameters": {"sigma": 1.0, "names": names}},
                     "angles": {"block": "experiments.blocks.LevellingAngles"}},
          "connections": [c for c in base["connections"] if c["from"].startswith("turbulence.")],
          "outputs": {"variables": ["platform.roll", "platform.pitch", "aircraft.phi_b", "aircraft.theta_b",
                                    "controller_roll.u", "controller_pitch.u"], "plot": ["platform.roll", "platform.pitch"]}}
    sc["connections"] += [{"from": f"aircraft.{a}", "to": f"platform.{p}"} for a, p in _BASE.items()]
    sc["connections"] += [{"from": f"sensor_noise.{n}", "to": f"platform.{n}"} for n in names]
    sc["connections"] += [{"from": f"platform.f[{i}]", "to": f"angles.f{i}"} for i in (1, 2, 3)]
    for axis, (u, gyro, _, _, _) in _AXES.items():
        sc["slaves"][f"adc_{axis}"] = {"block": "experiments.blocks.AveragingADC", "parameters": {"period": 1.0 / SAMPLE_RATE}}
        gains = {k: v for k, v in axis_gains(axis).items() if k in ("kp_pos", "ki_pos", "kp_rate", "ki_rate", "rate_limit")}
        sc["slaves"][f"controller_{axis}"] = {"block": "cosim.blocks.nested.NestedLoopController", "step_size": 1e-3,
                                              "parameters": {**gains, "mode": "levelling"}}
        sc["connections"] += [{"from": f"angles.{axis}", "to": f"adc_{axis}.u"},
                              {"from": f"adc_{axis}.y", "to": f"controller_{axis}.levelling"},
                              {"from": f"platform.{gyro}", "to": f"controller_{axis}.rate"},
                              {"from": f"controller_{axis}.u", "to": f"platform.{u}"}]
    sc["slaves"]["controller_azimuth"] = {"block": "cosim.blocks.nested.NestedLoopController", "step_size": 1e-3,
                                          "parameters": {**{k: v for k, v in axis_gains("pitch").items()
                                                            if k in ("kp_rate", "ki_rate")}, "mode": "manual"}}
    sc["connections"] += [{"from": "platform.w_gyro[3]", "to": "controller_azimuth.rate"},
                          {"from": "controller_azimuth.u", "to": "platform.u_azimuth"}]
    return sc


def turbulence_case(params: dict, seed: int) -> dict[str, float]:
    """One run at ``params["W20"]`` for ``params["duration"]`` s: RMS and 1σ of true roll and pitch after :data:`SETTLED` s, degrees."""
    duration = float(params.get("duration", 30.0))
    if duration <= SETTLED + 5.0:
        raise StudyError(f"duration must exceed {SETTLED + 5.0:g} s, got {duration:g}")
    sc = scenario(float(params["W20"]), duration=duration)
    sc["outputs"]["variables"] += ["adc_roll.y", "adc_pitch.y"]
    df = simulate(sc, stop_time=duration, seed=seed, label=f"three-axis W20 {params['W20']}")
    keep = df.index.to_numpy() >= SETTLED
    out = {}
    for axis in ("roll", "pitch"):
        x = np.degrees(df[f"platform.{axis}"].to_numpy())
        out[f"{axis}_rms"] = run_metrics.rms(x[keep])
        out[f"{axis}_sigma"] = float(np.std(x[keep]))
        out[f"{axis}_max"] = float(np.max(np.abs(x[keep])))
        # what the loop's accelerometer angle (the 50 Hz conversion, radians) gets wrong
        error = np.degrees(df[f"adc_{axis}.y"].to_numpy()[keep]) - x[keep]
        out[f"{axis}_acc_error_rms"] = run_metrics.rms(error)
        out[f"{axis}_follows_error"] = float(np.corrcoef(x[keep], -error)[0, 1]) if np.std(error) > 0 else 0.0
    out["base_roll_sigma"] = float(np.std(np.degrees(df["aircraft.phi_b"].to_numpy()[keep])))
    return out


def run(out: Path, *, seeds: int = 5, duration: float = 30.0, workers: int | None = None,
        progress: bool = True) -> dict:
    """Every severity × seed; writes ``report.md``, ``summary.json``, ``runs.csv`` and ``three_axis.png`` to ``out``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    started = time.perf_counter()
    gains = {axis: axis_gains(axis) for axis in _AXES}
    with cluster(workers) as address:
        table = run_cases("experiments.three_axis:turbulence_case", {"W20": list(SEVERITY.values())},
                          range(seeds), constants={"duration": duration}, name="three_axis", out=out / "sweeps",
                          scheduler=address, progress=progress)
    table.to_csv(out / "runs.csv", index=False)
    summary = {"seeds": seeds, "duration": duration, "settled_from": SETTLED, "gains": gains, "severity": {}}
    for label, w20 in SEVERITY.items():
        rows = table[table["W20"] == w20]
        summary["severity"][label] = {"W20": w20, **{m: interval(rows[m]) for m in
                                                     ("roll_rms", "pitch_rms", "base_roll_sigma", "roll_acc_error_rms",
                                                      "pitch_acc_error_rms", "roll_follows_error")}}
    fig, ax = plt.subplots(figsize=(8, 4))
    x = np.array(list(SEVERITY.values()))
    for axis, color in (("roll", "tab:blue"), ("pitch", "tab:red")):
        s = [summary["severity"][k][f"{axis}_rms"] for k in SEVERITY]
        mean = np.array([v["mean"] for v in s])
        err = np.array([[v["mean"] - v["ci95"][0], v["ci95"][1] - v["mean"]] for v in s]).T
        ax.errorbar(x, mean, yerr=err, marker="o", capsize=4, color=color, label=f"{axis}: RMS of the true angle")
    ax.set(xlabel="W20, wind at 20 ft [m/s] (0 calm, 7.7 light, 15.4 moderate, 23.1 severe)", ylabel="[deg]",
           title=f"ThreeAxisPlatform levelled on the raw accelerometer, t ≥ {SETTLED:g} s (mean, 95 % interval)")
    ax.grid(True)
    ax.legend()
    fig.tight_layout()
    fig.savefig(out / "three_axis.png", dpi=110)
    plt.close(fig)
    summary["wall_time"] = time.perf_counter() - started
    write_json(out / "summary.json", summary)
    _write_report(out / "report.md", summary)
    return summary


def tables(summary: dict) -> dict[str, str]:
    """The study's Markdown tables from ``summary.json`` alone: ``severity`` (one row each) and ``gains`` (per axis)."""
    rows = "\n".join(
        f"| {label} | {s['W20']:g} | {_ci(s['base_roll_sigma'])} | {_ci(s['roll_acc_error_rms'])} | {_ci(s['roll_rms'])} | "
        f"{s['roll_follows_error']['mean']:.2f} | {_ci(s['pitch_acc_error_rms'])} | {_ci(s['pitch_rms'])} |"
        for label, s in summary["severity"].items())
    gains = "\n".join(f"| {axis} | {v['kp_pos']:.3g} | {v['ki_pos']:.3g} | {v['kp_rate']:.3g} | {v['ki_rate']:.3g} | "
                      f"{v['crossover_hz']:.3g} Hz | {v['phase_margin_deg']:.1f}° | {v['gain_margin_db']:.1f} dB |"
                      for axis, v in summary["gains"].items())
    return {"severity": "| turbulence | W20 [m/s] | aircraft roll 1σ | accelerometer roll error RMS | frame roll RMS | "
                        "corr(frame roll, −error) | accelerometer pitch error RMS | frame pitch RMS |\n"
                        "|---|---|---|---|---|---|---|---|\n" + rows,
            "gains": "| axis | kp_pos | ki_pos | kp_rate | ki_rate | crossover | PM | GM |\n"
                     "|---|---|---|---|---|---|---|---|\n" + gains}


def reading(summary: dict) -> str:
    """What the table says, every number from ``summary``: where the frame's roll exceeds the aircraft's, and why."""
    sev = summary["severity"]
    windy = [k for k, s in sev.items() if s["W20"] > 0]
    worse = [k for k in windy if sev[k]["roll_rms"]["mean"] > sev[k]["base_roll_sigma"]["mean"]]
    corr = [sev[k]["roll_follows_error"]["mean"] for k in windy]
    pitch_less = all(sev[k]["pitch_rms"]["mean"] < sev[k]["roll_rms"]["mean"] for k in windy)
    text = (f"The frame's roll RMS goes from {sev[next(iter(sev))]['roll_rms']['mean']:.3f}° ({next(iter(sev))}) to "
            f"{sev[list(sev)[-1]]['roll_rms']['mean']:.3f}° ({list(sev)[-1]}), and exceeds the aircraft's own roll 1σ "
            + (f"in {', '.join(worse)} turbulence" if worse else "in none of the cases") + ". ")
    if corr:
        text += (f"The converter's roll angle is wrong by the gusts' lateral accelerations (read as tilt); the levelling "
                 f"loop drives that angle to zero, so the frame takes on minus the error: correlation "
                 f"{min(corr):.2f}–{max(corr):.2f} in turbulence. ")
    if windy:
        text += ("Pitch suffers less than roll in every turbulent case (the longitudinal gust accelerations are smaller)."
                 if pitch_less else "Pitch is not smaller than roll in every turbulent case.")
    return text


def docs_section(summary: dict, out: str) -> str:
    """The generated Markdown of ``<!-- paper:three-axis -->`` in docs/paper.md: origin, table, reading."""
    return (f"Generated by `python -m experiments.three_axis --out {out} --docs DOC`: {summary['seeds']} seeds × "
            f"{len(summary['severity'])} severities, {summary['duration']:g} s runs from {START_DEG:g}° in roll and "
            f"pitch, statistics from {summary['settled_from']:g} s; wall time {summary['wall_time']:.0f} s. "
            f"`{out}/report.md` has the gains.\n\n{tables(summary)['severity']}\n\n{reading(summary)}")


def _write_report(path: Path, summary: dict) -> None:
    tab = tables(summary)
    path.write_text(f"""# ThreeAxisPlatform: levelling roll and pitch under turbulence

{summary['seeds']} seeds per severity, runs of {summary['duration']:g} s from {START_DEG:g}° in roll and pitch,
statistics from {summary['settled_from']:g} s; raw accelerometer feedback through the 50 Hz converters; wall time
{summary['wall_time']:.0f} s. Mean and 95 % interval over the seeds (`runs.csv` has every run).

{tab['severity']}

Gains (loop design of `experiments/design.py` on each axis of the ThreeAxisPlatform FMU, same targets as the pitch axis):

{tab['gains']}

"Accelerometer error" is the converter's angle (what the loop reads) minus the true angle: in
turbulence it reads the aircraft's horizontal accelerations as tilt. The levelling loop drives the
measured angle to zero, so the frame takes on minus that error: the correlation column says how
much of the frame's roll is that (1 = all of it).

{reading(summary)}

![three_axis.png](three_axis.png)
""")


def _ci(s: dict) -> str:
    lo, hi = s["ci95"]
    return f"{s['mean']:.3f}° [{lo:.3f}, {hi:.3f}]"


def main(argv: list[str] | None = None) -> int:
    """Command line (see the module docstring)."""
    parser = argparse.ArgumentParser(prog="python -m experiments.three_axis", description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, required=True)
    parser.add_argument("--seeds", type=int, default=5)
    parser.add_argument("--duration", type=float, default=30.0, help="run length, s (> 15)")
    parser.add_argument("--workers", type=int, default=None)
    parser.add_argument("--docs", type=Path, default=None,
                        help="also rewrite this document's <!-- paper:three-axis --> section")
    args = parser.parse_args(argv)

    def study() -> dict:
        summary = run(args.out, seeds=args.seeds, duration=args.duration, workers=args.workers)
        if args.docs is not None:
            from experiments import paper_docs

            args.docs.write_text(paper_docs.rewrite(args.docs.read_text(), "three-axis", docs_section(summary, str(args.out))))
        return summary

    return run_cli(study, args.out)


if __name__ == "__main__":
    sys.exit(main())
