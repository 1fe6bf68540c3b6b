"""Benchmark of the co-simulation master (``python -m bench cosim``).

1. Per-step cost of the master over a hand-written fmpy loop that drives the same two FMUs
   (AircraftDisturbance → PitchAxis, the five base-motion connections) in the same process.
2. Real-time factor of the example scenario ``pitch_levelling.toml`` at 1 kHz, and a profile
   of what dominates its cost.
3. Soft real-time pacing of the example (achieved factor, deadline misses).
4. Convergence order of split vs monolithic two-mass FMUs (CS and ME), from the test models.
"""

from __future__ import annotations

import cProfile
import io
import pstats
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
SCENARIO = ROOT / "experiments" / "scenarios" / "pitch_levelling.toml"
BUILD = ROOT / "fmus" / "build"
LINKS = ["theta_b", "q_b", "dq_b", "ax_b", "az_b"]


def _hand_loop(n_steps: int, h: float) -> float:
    """What an FMPy user writes: FMU2Slave, setReal/doStep/getReal per step. Seconds per step."""
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave

    fmus = {}
    for name in ("AircraftDisturbance", "PitchAxis"):
        path = BUILD / f"{name}.fmu"
        md = read_model_description(str(path))
        vrs = {v.name: v.valueReference for v in md.modelVariables}
        fmu = FMU2Slave(guid=md.guid, unzipDirectory=extract(str(path)), modelIdentifier=md.coSimulation.modelIdentifier,
                        instanceName=name)
        fmu.instantiate()
        fmu.setupExperiment(startTime=0.0)
        fmu.enterInitializationMode()
        fmu.exitInitializationMode()
        fmus[name] = (fmu, vrs)
    air, avr = fmus["AircraftDisturbance"]
    plat, pvr = fmus["PitchAxis"]
    out_vr = [avr[n] for n in LINKS]
    in_vr = [pvr[n] for n in LINKS]
    t = 0.0
    t0 = time.perf_counter()
    for k in range(n_steps):
        air.doStep(currentCommunicationPoint=t, communicationStepSize=h)
        plat.setReal(in_vr, air.getReal(out_vr))
        plat.doStep(currentCommunicationPoint=t, communicationStepSize=h)
        t = (k + 1) * h
    dt = (time.perf_counter() - t0) / n_steps
    for fmu, _ in fmus.values():
        fmu.terminate()
        fmu.freeInstance()
    return dt


def _master_pair(n_steps: int, h: float) -> float:
    import cosim

    sc = {"experiment": {"stop_time": n_steps * h, "step_size": h, "output_interval": n_steps * h},
          "slaves": {"air": {"fmu": str(BUILD / "AircraftDisturbance.fmu")},
                     "plat": {"fmu": str(BUILD / "PitchAxis.fmu"), "direct_feedthrough": LINKS}},
          "connections": [{"from": f"air.{n}", "to": f"plat.{n}"} for n in LINKS],
          "outputs": {"variables": ["plat.theta"]}}
    r = cosim.simulate(sc, progress=False)
    return r.statistics.wall_time / r.statistics.steps


def _convergence() -> dict:
    import cosim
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
    del cosim
    return res


def run() -> dict:
    import cosim

    summary = []
    out: dict = {}
    if not (BUILD / "PitchAxis.fmu").is_file() or not (BUILD / "AircraftDisturbance.fmu").is_file():
        return {"summary": ["SKIPPED: fmus/build/PitchAxis.fmu or AircraftDisturbance.fmu missing (run `make fmus`)"]}
    h, n = 0.001, 5000
    # 1. master vs hand-written loop, interleaved, best of 3 each (shared machine)
    hand, master = [], []
    for _ in range(3):
        hand.append(_hand_loop(n, h))
        master.append(_master_pair(n, h))
    ratio = min(master) / min(hand)
    out["pair"] = {"hand_us_per_step": 1e6 * min(hand), "master_us_per_step": 1e6 * min(master), "ratio": ratio}
    summary.append(f"master vs hand-written fmpy loop (AircraftDisturbance -> PitchAxis, 5 links, CS, 1 kHz): "
                   f"{1e6 * min(master):.1f} vs {1e6 * min(hand):.1f} us/step, ratio {ratio:.2f} (target <= 1.3)")
    # 2. example scenario: real-time factor and profile
    rtf = []
    for _ in range(3):
        r = cosim.simulate(SCENARIO, progress=False)
        rtf.append(r.statistics.real_time_factor)
    st = r.statistics
    out["example"] = {"real_time_factor": max(rtf), "per_slave": st.per_slave, "wall_time": st.wall_time}
    slaves_us = sum(d["time"] for d in st.per_slave.values()) / st.steps * 1e6
    summary.append(f"pitch_levelling.toml at 1 kHz (2 CS FMUs + PID + 2 noise blocks): real-time factor {max(rtf):.1f}x "
                   f"(target >= 50x); {1e6 * st.wall_time / st.steps:.1f} us/step, of which slaves {slaves_us:.1f} us: "
                   + ", ".join(f"{k} {v['us_per_step']:.1f}" for k, v in st.per_slave.items()))
    prof = cProfile.Profile()
    prof.enable()
    cosim.simulate(SCENARIO, stop_time=2.0, progress=False)
    prof.disable()
    s = io.StringIO()
    stats = pstats.Stats(prof, stream=s).sort_stats("tottime")
    stats.print_stats(8)
    top = []
    for (file, line, fn), (cc, nc, tt, ct, _) in sorted(stats.stats.items(), key=lambda kv: -kv[1][2])[:6]:
        top.append({"function": f"{Path(file).name}:{fn}", "calls": nc, "tottime_s": tt})
    out["profile_top"] = top
    summary.append("profile (tottime): " + "; ".join(f"{t['function']} {t['tottime_s']:.3f} s" for t in top[:5]))
    # 3. real-time pacing
    r = cosim.simulate(SCENARIO, stop_time=2.0, real_time=True, progress=False)
    st = r.statistics
    out["real_time"] = {"factor": st.real_time_factor, "misses": st.deadline_misses, "max_lateness_s": st.max_lateness}
    summary.append(f"--real-time (2 s of the example): achieved factor {st.real_time_factor:.3f}, "
                   f"{st.deadline_misses} deadline misses of {st.steps}, max lateness {1e3 * st.max_lateness:.2f} ms")
    # 4. convergence orders
    try:
        conv = _convergence()
        out["convergence"] = conv
        for iface, c in conv.items():
            summary.append(f"split two-mass {iface.upper()} vs monolithic FMU, h = 16/8/4/2 ms: max error "
                           + ", ".join(f"{e:.2e}" for e in c["max_error"]) + "; orders "
                           + ", ".join(f"{o:.2f}" for o in c["orders"]) + (" (predicted 1)" if iface == "cs" else " (predicted 2)"))
    except ImportError as exc:
        summary.append(f"convergence: skipped ({exc})")
    out["summary"] = summary
    return out


if __name__ == "__main__":
    import json

    print(json.dumps(run(), indent=2, default=str))
