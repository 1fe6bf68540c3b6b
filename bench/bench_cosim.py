"""Benchmark of the co-simulation master (``python -m bench cosim``).

Every figure is the median over repeats (with the min–max), measured in this run beside its
baseline, because the machines are shared and noisy.

1. The master against a hand-written fmpy loop on the same two FMUs (AircraftDisturbance →
   PitchAxis, the five base-motion links).
2. The levelling loops at 1 kHz: ``pitch_levelling.toml`` and the study's ``levelling.toml``
   with the 50 Hz converter and our adaptive Kalman filter at 50 Hz (as
   ``experiments.levelling.configure`` builds it), beside a hand-written fmpy loop doing the same
   work (both FMUs, seeded noise, the PID); with the compiled inner loop and without it (the
   Python path, same results), and the breakdown of a base step into each slave's share (its
   time over all base steps: a 50 Hz slave's cost per call / 20) and the master's (the rest).
3. Model Exchange against Co-Simulation: ``PitchAxis`` in the example loop, µs per step of the
   platform slave (DOPRI5 in the compiled loop; CVode, persistent; LSODA, restarted every step).
4. Soft real-time pacing, convergence orders of split vs monolithic FMUs, and a profile.

The numbers table of ``docs/cosim.md`` is rewritten from these results (:func:`write_docs`).
"""

from __future__ import annotations

import cProfile
import io
import math
import os
import pstats
import statistics
import tempfile
import time
from pathlib import Path

import numpy as np

from bench.docs import fmt, spread, write_block

ROOT = Path(__file__).resolve().parents[1]
SCENARIO = ROOT / "experiments" / "scenarios" / "pitch_levelling.toml"
BUILD = ROOT / "fmus" / "build"
#: AircraftDisturbance output -> PitchAxis input (the base rate is der() of the base angle)
LINKS = {"theta_b": "theta_b", "q_b": "der(theta_b)", "ax_b": "ax_b", "az_b": "az_b"}
#: AircraftDisturbance output -> the PitchAxis input it is the time derivative of (derivative = 1)
SLOPES = {"dq_b": "der(theta_b)"}
SENSOR_NOISE = ["n_ax", "n_az", "n_bx", "n_bz", "n_gyro", "n_enc", "n_pos"]
TURBULENCE = ["n_u", "n_v", "n_w", "n_p", "n_vx", "n_vy", "n_vz"]
DOCS = ROOT / "docs" / "cosim.md"
REPEATS = 5


def _open_cs(name: str):
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave

    path = BUILD / f"{name}.fmu"
    md = read_model_description(str(path))
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=extract(str(path)), modelIdentifier=md.coSimulation.modelIdentifier,
                    instanceName=name)
    fmu.instantiate()
    fmu.setupExperiment(startTime=0.0)
    return fmu, {v.name: v.valueReference for v in md.modelVariables}


def _timed(fmus, step, n_steps: int, h: float) -> float:
    """Seconds per step of ``step(k, t)`` over ``n_steps``; then the FMUs are freed."""
    t0 = time.perf_counter()
    for k in range(n_steps):
        step(k, k * h)
    dt = (time.perf_counter() - t0) / n_steps
    for fmu in fmus:
        fmu.terminate()
        fmu.freeInstance()
    return dt


def _initialized(*fmus) -> None:
    for fmu in fmus:
        fmu.enterInitializationMode()
        fmu.exitInitializationMode()


def _hand_pair(n_steps: int, h: float) -> float:
    """What an FMPy user writes: FMU2Slave, setReal/doStep/getReal per step. Seconds per step."""
    (air, avr), (plat, pvr) = _open_cs("AircraftDisturbance"), _open_cs("PitchAxis")
    _initialized(air, plat)
    out_vr, in_vr = [avr[n] for n in LINKS], [pvr[n] for n in LINKS.values()]
    slope_out, slope_in, order = [avr[n] for n in SLOPES], [pvr[n] for n in SLOPES.values()], [1] * len(SLOPES)

    def step(k: int, t: float) -> None:
        air.doStep(currentCommunicationPoint=t, communicationStepSize=h)
        plat.setReal(in_vr, air.getReal(out_vr))
        plat.setRealInputDerivatives(slope_in, order, air.getReal(slope_out))
        plat.doStep(currentCommunicationPoint=t, communicationStepSize=h)

    return _timed((air, plat), step, n_steps, h)


def _hand_levelling(n_steps: int, h: float) -> float:
    """The example loop written by hand on fmpy: both FMUs, numpy noise, the PID. Seconds per step."""
    from cosim.blocks.pid import PID

    (air, avr), (plat, pvr) = _open_cs("AircraftDisturbance"), _open_cs("PitchAxis")
    plat.setReal([pvr["phi0"], pvr["h_noise"]], [0.0872664626, h])
    _initialized(air, plat)
    pid = PID(kp=240.0, ki=100.0, kd=53.0, use_rate_input=True, u_min=-24.0, u_max=24.0, mode="levelling")
    pid.initialize(0.0)
    rng = np.random.default_rng(1)
    noise_p, noise_a = rng.standard_normal((n_steps, 7)), rng.standard_normal((n_steps, 7))
    link_out = [avr[n] for n in LINKS]
    slope_out, slope_in, order = [avr[n] for n in SLOPES], [pvr[n] for n in SLOPES.values()], [1] * len(SLOPES)
    air_in = [avr[n] for n in TURBULENCE]
    plat_in = [pvr[n] for n in SENSOR_NOISE] + [pvr[n] for n in LINKS.values()] + [pvr["u"]]
    meas = [pvr["theta_acc"], pvr["w_gyro"]]

    def step(k: int, t: float) -> None:
        air.setReal(air_in, noise_a[k].tolist())
        air.doStep(currentCommunicationPoint=t, communicationStepSize=h)
        plat.setReal(plat_in, noise_p[k].tolist() + air.getReal(link_out) + [pid["u"]])
        plat.setRealInputDerivatives(slope_in, order, air.getReal(slope_out))
        plat.doStep(currentCommunicationPoint=t, communicationStepSize=h)
        pid["measurement"], pid["rate"] = plat.getReal(meas)
        pid.step(t, h)

    return _timed((air, plat), step, n_steps, h)


def _pair_scenario(n_steps: int, h: float) -> dict:
    return {"experiment": {"stop_time": n_steps * h, "step_size": h, "output_interval": n_steps * h},
            "slaves": {"air": {"fmu": str(BUILD / "AircraftDisturbance.fmu")},
                       "plat": {"fmu": str(BUILD / "PitchAxis.fmu"), "direct_feedthrough": list(LINKS.values())}},
            "connections": [{"from": f"air.{a}", "to": f"plat.{p}"} for a, p in LINKS.items()]
            + [{"from": f"air.{a}", "to": f"plat.{p}", "derivative": 1} for a, p in SLOPES.items()],
            "outputs": {"variables": ["plat.theta"]}}


def _study_scenario() -> dict:
    """``levelling.toml`` as the study runs it with our filter: 50 Hz converter + AKF block at 50 Hz.

    The filter model is a fixed ARIMA(3,1,1) of the paper's form (the cost does not depend on
    the fitted numbers)."""
    from estimator.identify import ArimaModel
    from experiments.levelling import configure, load_base_scenario

    model = ArimaModel(order=(3, 1, 1), ar=[0.6, -0.2, 0.1], ma=[0.3], sigma2=1e-4, r=1e-3, rate=50.0).state_space()
    return configure(load_base_scenario(), phi0_deg=5.0, variant="adaptive", model=model)


def _run(scenario, native: bool, **kw):
    """One run of the master; ``native=False`` forces the Python path (same results, slower)."""
    import cosim
    from cosim import execution
    from cosim.algorithm import FixedStepAlgorithm

    saved = execution.FixedStepAlgorithm
    execution.FixedStepAlgorithm = lambda system: FixedStepAlgorithm(system, use_native=native)
    try:
        return cosim.simulate(scenario, progress=False, **kw)
    finally:
        execution.FixedStepAlgorithm = saved


def _loop(label: str, scenario, hand_steps: int) -> tuple[dict, str]:
    """Real-time factor (median, min–max) with and without the compiled loop, and the hand loop."""
    fast, fast_cpu, slow, hand, stats = [], [], [], [], []
    for _ in range(REPEATS):
        r = _run(scenario, True)
        fast.append(r.statistics.real_time_factor)
        fast_cpu.append(r.statistics.cpu_real_time_factor)
        stats.append(r.statistics)
        slow.append(_run(scenario, False).statistics.real_time_factor)
        hand.append(1e-3 / _hand_levelling(hand_steps, 1e-3))
    median_run = sorted(stats, key=lambda s: s.real_time_factor)[len(stats) // 2]
    # per base step, so that the slaves' shares and the master's add up to the cost of a step
    # (a slave at 50 Hz costs its µs per call / 20); the slaves' times are taken around each
    # slave's step, in C for the slaves the kernel steps
    per_base = {k: 1e6 * v["time"] / median_run.steps for k, v in median_run.per_slave.items()}
    us_per_step = 1e6 * median_run.wall_time / median_run.steps
    res = {"native": spread(fast), "native_cpu": spread(fast_cpu), "python": spread(slow), "hand_fmpy": spread(hand),
           "per_slave_us": per_base,
           "per_call_us": {k: v["us_per_step"] for k, v in median_run.per_slave.items()},
           "calls": {k: v["steps"] for k, v in median_run.per_slave.items()},
           "us_per_step": us_per_step, "master_us_per_step": us_per_step - sum(per_base.values())}
    ratio = res["native"]["median"] / res["hand_fmpy"]["median"]
    slow_calls = [f"{k} {res['per_call_us'][k]:.1f} us per call at 1/{median_run.steps // n} of the steps"
                  for k, n in res["calls"].items() if 0 < n < median_run.steps]
    line = (f"{label} at 1 kHz: real-time factor {fmt(res['native'])}x (target >= 100x; by the process's CPU "
            f"time {fmt(res['native_cpu'])}x); Python path "
            f"{fmt(res['python'])}x; hand-written fmpy loop {fmt(res['hand_fmpy'])}x (master/hand {ratio:.2f}); "
            f"{us_per_step:.1f} us/step (median run), per slave per base step: "
            + ", ".join(f"{k} {v:.2f}" for k, v in per_base.items())
            + f"; master {res['master_us_per_step']:.2f}" + (f" ({'; '.join(slow_calls)})" if slow_calls else ""))
    res["ratio_to_hand"] = ratio
    return res, line


def _me_vs_cs() -> tuple[dict, str]:
    """µs per step of the platform slave in the example loop, CS vs ME (CVode; LSODA restarted)."""
    import cosim

    per = {"cs": [], "me-dopri5": [], "me-cvode": [], "me-lsoda": []}
    refused: dict[str, str] = {}
    for _ in range(REPEATS):
        for key, iface, solver, stop in (("cs", "cs", None, 4.0), ("me-dopri5", "me", {"method": "DOPRI5"}, 4.0),
                                         ("me-cvode", "me", {"method": "CVode"}, 1.0),
                                         ("me-lsoda", "me", {"method": "LSODA"}, 0.5)):
            if key in refused:
                continue
            sc = cosim.load_scenario(SCENARIO)
            sc.slaves["platform"].interface = iface
            if solver:
                sc.slaves["platform"].solver = solver
            try:
                r = cosim.simulate(sc, stop_time=stop, progress=False)
            except cosim.ScenarioError as exc:  # DOPRI5 without the compiled loop (no gcc)
                refused[key] = str(exc)
                continue
            per[key].append(r.statistics.per_slave["platform"]["us_per_step"])
    res = {k: spread(v) if v else None for k, v in per.items()}
    res["refused"] = refused
    res["ratio_dopri5"] = res["me-dopri5"]["median"] / res["cs"]["median"] if res["me-dopri5"] else math.nan
    res["ratio_cvode"] = res["me-cvode"]["median"] / res["cs"]["median"]
    res["ratio_lsoda"] = res["me-lsoda"]["median"] / res["cs"]["median"]
    dopri5 = (f"{fmt(res['me-dopri5'], 2)} = {res['ratio_dopri5']:.2f}x CS (target <= 3x)" if res["me-dopri5"]
              else f"refused ({refused.get('me-dopri5')})")
    line = (f"PitchAxis in the example loop, us per step of the platform slave: CS {fmt(res['cs'], 2)}, "
            f"ME with DOPRI5 (compiled loop, step size kept, events handed to Python) {dopri5}, "
            f"ME with CVode (persistent; C callbacks when the loop is built) {fmt(res['me-cvode'], 2)} = "
            f"{res['ratio_cvode']:.1f}x CS, "
            f"ME with LSODA (restarted every step) {fmt(res['me-lsoda'], 2)} = {res['ratio_lsoda']:.1f}x CS")
    return res, line


def _convergence() -> dict:
    from cosim import Connection, Execution, System
    from cosim.slaves.factory import open_fmu
    from fmus import build

    models = ROOT / "tests" / "cosim" / "models"
    out = Path(tempfile.mkdtemp(prefix="bench_cosim_"))
    p = {m: build([models / f"{m}.mo"], m, out) for m in ("Mass1", "Mass2Coupling", "TwoMasses")}
    tight = {"method": "DOP853", "rtol": 1e-11, "atol": 1e-13}
    ms = 1_000_000
    ref = Execution(System([open_fmu("m", p["TwoMasses"], "me", solver=tight)], [], 16 * ms), 0, 2000 * ms,
                    output_interval_ns=80 * ms, outputs=["m.x1"]).run()["m.x1"]
    res = {}
    for iface in ("cs", "me"):
        errs = []
        for h in (16, 8, 4, 2):
            kw = {"solver": tight} if iface == "me" else {}
            a, b = open_fmu("a", p["Mass1"], iface, **kw), open_fmu("b", p["Mass2Coupling"], iface, **kw)
            conns = [Connection("a.x1", "b.x1"), Connection("a.v1", "b.v1"), Connection("b.F", "a.F")]
            r = Execution(System([a, b], conns, h * ms, feedthrough={"a": False}), 0, 2000 * ms,
                          output_interval_ns=80 * ms, outputs=["a.x1"]).run()
            errs.append(float(np.max(np.abs(r["a.x1"] - ref))))
        res[iface] = {"steps_ms": [16, 8, 4, 2], "max_error": errs,
                      "orders": [float(np.log2(errs[i] / errs[i + 1])) for i in range(3)]}
    return res


def _profile() -> list[dict]:
    import cosim

    prof = cProfile.Profile()
    prof.enable()
    cosim.simulate(SCENARIO, stop_time=2.0, progress=False)
    prof.disable()
    stats = pstats.Stats(prof, stream=io.StringIO())
    top = []
    for (file, _, fn), (_, nc, tt, _, _) in sorted(stats.stats.items(), key=lambda kv: -kv[1][2])[:6]:
        top.append({"function": f"{Path(file).name}:{fn}", "calls": nc, "tottime_s": tt})
    return top


def run() -> dict:
    import cosim

    if not (BUILD / "PitchAxis.fmu").is_file() or not (BUILD / "AircraftDisturbance.fmu").is_file():
        return {"summary": ["SKIPPED: fmus/build/PitchAxis.fmu or AircraftDisturbance.fmu missing (run `make fmus`)"]}
    from cosim import native

    summary = [f"compiled inner loop: {'built' if native.load() is not None else 'NOT available (Python path only)'}"]
    out: dict = {"repeats": REPEATS, "load_average": [os.getloadavg()[0]]}
    h, n = 0.001, 5000
    # 1. master vs hand-written loop on the FMU pair, interleaved
    hand, master = [], []
    for _ in range(REPEATS):
        hand.append(1e6 * _hand_pair(n, h))
        r = cosim.simulate(_pair_scenario(n, h), progress=False)
        master.append(1e6 * r.statistics.wall_time / r.statistics.steps)
    out["pair"] = {"hand_us_per_step": spread(hand), "master_us_per_step": spread(master),
                   "ratio": statistics.median(master) / statistics.median(hand)}
    summary.append(f"master vs hand-written fmpy loop (AircraftDisturbance -> PitchAxis, 5 links, CS, 1 kHz): "
                   f"{fmt(out['pair']['master_us_per_step'])} vs {fmt(out['pair']['hand_us_per_step'])} us/step, "
                   f"ratio {out['pair']['ratio']:.2f}")
    # 2. the levelling loops
    out["example"], line = _loop("pitch_levelling.toml (2 CS FMUs + PID + 2 noise blocks)", SCENARIO, 5000)
    summary.append(line)
    out["study"], line = _loop("levelling.toml + 50 Hz ADC + our AKF at 50 Hz (the study's loop)", _study_scenario(), 5000)
    summary.append(line)
    # 3. ME vs CS
    out["me_vs_cs"], line = _me_vs_cs()
    summary.append(line)
    # 4. pacing, convergence, profile
    r = cosim.simulate(SCENARIO, stop_time=2.0, real_time=True, progress=False)
    st = r.statistics
    out["real_time"] = {"factor": st.real_time_factor, "misses": st.deadline_misses, "max_lateness_s": st.max_lateness}
    summary.append(f"--real-time (2 s of the example): achieved factor {st.real_time_factor:.3f}, "
                   f"{st.deadline_misses} deadline misses of {st.steps}, max lateness {1e3 * st.max_lateness:.2f} ms")
    try:
        conv = _convergence()
        out["convergence"] = conv
        for iface, c in conv.items():
            summary.append(f"split two-mass {iface.upper()} vs monolithic FMU, h = 16/8/4/2 ms: max error "
                           + ", ".join(f"{e:.2e}" for e in c["max_error"]) + "; orders "
                           + ", ".join(f"{o:.2f}" for o in c["orders"]) + (" (predicted 1)" if iface == "cs" else " (predicted 2)"))
    except ImportError as exc:
        summary.append(f"convergence: skipped ({exc})")
    out["profile_top"] = _profile()
    summary.append("profile of the example (tottime): "
                   + "; ".join(f"{t['function']} {t['tottime_s']:.3f} s" for t in out["profile_top"][:5]))
    out["load_average"].append(os.getloadavg()[0])
    summary.append("1-minute load average at the start and the end: " + " / ".join(f"{x:.1f}" for x in out["load_average"])
                   + f" ({os.cpu_count()} CPUs)")
    out["summary"] = summary
    write_docs(out)
    return out


def _breakdown(loop: dict) -> str:
    """µs per base step of a :func:`_loop` result: the total, each slave's share and the master's."""
    return (f"{loop['us_per_step']:.1f}: " + ", ".join(f"{k} {v:.2f}" for k, v in loop["per_slave_us"].items())
            + f", master {loop['master_us_per_step']:.2f}")


def docs_table(res: dict) -> str:
    """The "Measured" table of docs/cosim.md from a :func:`run` result."""
    pair, ex, st, me = res["pair"], res["example"], res["study"], res["me_vs_cs"]
    rows = [
        ("master vs hand-written fmpy loop, AircraftDisturbance → PitchAxis (CS, 1 kHz), µs/step",
         f"{fmt(pair['master_us_per_step'])} vs {fmt(pair['hand_us_per_step'])}, ratio {pair['ratio']:.2f}"),
        ("`pitch_levelling.toml` at 1 kHz, real-time factor (wall clock; by CPU time)",
         f"{fmt(ex['native'])}×; {fmt(ex['native_cpu'])}× (Python path {fmt(ex['python'])}×; hand-written fmpy loop "
         f"{fmt(ex['hand_fmpy'])}×)"),
        ("its cost per base step, µs: the total, each slave's share, the master's", _breakdown(ex)),
        ("the study's loop (`levelling.toml` + 50 Hz ADC + our AKF at 50 Hz), real-time factor (wall clock; by CPU time)",
         f"{fmt(st['native'])}×; {fmt(st['native_cpu'])}× (Python path {fmt(st['python'])}×; hand-written fmpy "
         f"loop {fmt(st['hand_fmpy'])}×)"),
        ("its cost per base step, µs: the total, each slave's share, the master's", _breakdown(st)),
        ("PitchAxis step in the loop, µs: CS / ME DOPRI5 / ME CVode / ME LSODA",
         f"{fmt(me['cs'], 2)} / "
         + (f"{fmt(me['me-dopri5'], 2)} ({me['ratio_dopri5']:.2f}× CS)" if me["me-dopri5"] else "refused (no compiled loop)")
         + f" / {fmt(me['me-cvode'], 2)} ({me['ratio_cvode']:.0f}× CS) / {fmt(me['me-lsoda'], 2)} ({me['ratio_lsoda']:.0f}× CS)"),
        ("`--real-time`, 2 s", f"achieved factor {res['real_time']['factor']:.3f}; {res['real_time']['misses']} deadline misses"),
    ]
    if "convergence" in res:
        for iface, c in res["convergence"].items():
            rows.append((f"split two-mass vs monolithic, {iface.upper()}, orders at h = 16/8/4/2 ms",
                         ", ".join(f"{o:.2f}" for o in c["orders"])))
    load = " / ".join(f"{x:.1f}" for x in res.get("load_average", []))
    lines = [f"Generated by `make bench` ({time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}; median (min–max) of "
             f"{res['repeats']} runs on a shared 2-core machine, 1-minute load average {load} at the start / end), from "
             "`bench/out/bench_cosim.json`.", "",
             "| what | value |", "|---|---|"]
    lines += [f"| {a} | {b} |" for a, b in rows]
    return "\n".join(lines)


def write_docs(res: dict, path: Path = DOCS) -> None:
    """Replace the generated block of ``docs/cosim.md`` with :func:`docs_table`."""
    write_block(path, "cosim", docs_table(res))


if __name__ == "__main__":
    import json

    print(json.dumps(run(), indent=2, default=str))
