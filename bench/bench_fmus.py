"""Compiler benchmarks: build time per model; cost of one Co-Simulation step of the pitch axis.

Build time is also measured with the runtime's object cache empty (every build compiles the
runtime, as before the cache) against warm, repeated, in the same run.

The step cost is a ratio against fmpy's own loop over the *same* FMU in Model Exchange with
fmpy's CVode, measured in the same run (the machines are shared; absolute times drift).
"""

from __future__ import annotations

import tempfile
import time
from pathlib import Path

from fmpy import extract, read_model_description, simulate_fmu
from fmpy.fmi2 import FMU2Slave

import fmus.package
from bench.docs import fmt, spread, write_block
from fmus import build

ROOT = Path(__file__).parents[1]
MODELS = [
    (ROOT / "tests/fmus/models/PitchTest.mo", "PitchTest.Axis"),
    (ROOT / "tests/fmus/models/Loops.mo", "Loops.Gear"),
    (ROOT / "tests/fmus/models/Loops.mo", "Loops.NonlinearLoop"),
    (ROOT / "modelica/StabilizedPlatform", "StabilizedPlatform.Systems.PitchAxis"),
    (ROOT / "modelica/StabilizedPlatform", "StabilizedPlatform.Systems.ThreeAxisPlatform"),
    (ROOT / "modelica/StabilizedPlatform", "StabilizedPlatform.Systems.AircraftDisturbance"),
]
STEP = 1e-3
STEPS = 5000
REPEATS = 5
DOC = ROOT / "docs/fmus.md"


def _build_cache(tmp: Path) -> dict:
    """Seconds per build of a small and a library model, runtime cache cold (emptied each time) and warm."""
    out = {}
    for source, model in (MODELS[0], MODELS[3]):
        warm, cold = [], []
        for k in range(REPEATS):
            for times, cache in ((cold, tmp / f"cold-cache-{model}-{k}"), (warm, fmus.package.CACHE)):
                default, fmus.package.CACHE = fmus.package.CACHE, cache
                try:
                    started = time.perf_counter()
                    build([source], model, tmp)
                    times.append(time.perf_counter() - started)
                finally:
                    fmus.package.CACHE = default
        out[model] = {"cold": spread(cold), "warm": spread(warm), "ratio": spread([c / w for c, w in zip(cold, warm)])}
    return out


def _cache_block(cache: dict) -> str:
    rows = [f"| `{m}` | {fmt(r['cold'], 2)} | {fmt(r['warm'], 2)} | {fmt(r['ratio'], 2)} |" for m, r in cache.items()]
    return "\n".join([f"Build time in seconds, median (min–max) of {REPEATS} builds each, interleaved "
                      "(`make bench`, `bench/out/bench_fmus.json`):", "",
                      "| model | runtime compiled (cache empty) | runtime from the cache | ratio |",
                      "|---|---|---|---|", *rows])


def _cs_loop(path: Path, n: int, h: float, start: dict[str, float] | None = None) -> float:
    """Seconds per doStep + get of one output, through fmpy's low-level wrapper."""
    md = read_model_description(str(path))
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=extract(str(path)), modelIdentifier=md.coSimulation.modelIdentifier)
    fmu.instantiate()
    refs = {v.name: v.valueReference for v in md.modelVariables}
    for name, value in (start or {}).items():
        fmu.setReal([refs[name]], [value])
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    vr = [md.modelVariables[0].valueReference]
    started = time.perf_counter()
    for k in range(n):
        fmu.doStep(k * h, h)
        fmu.getReal(vr)
    elapsed = time.perf_counter() - started
    fmu.terminate()
    fmu.freeInstance()
    return elapsed / n


def _fmpy_me_cvode(path: Path, n: int, h: float) -> float:
    started = time.perf_counter()
    simulate_fmu(str(path), fmi_type="ModelExchange", solver="CVode", step_size=h, output_interval=h,
                 stop_time=n * h, relative_tolerance=1e-6)
    return (time.perf_counter() - started) / n


def _fmpy_cs(path: Path, n: int, h: float) -> float:
    started = time.perf_counter()
    simulate_fmu(str(path), fmi_type="CoSimulation", output_interval=h, stop_time=n * h, relative_tolerance=1e-6)
    return (time.perf_counter() - started) / n


def run() -> dict:
    """Build every benchmark model, then time the pitch axis's Co-Simulation step."""
    results: dict = {"build_seconds": {}, "summary": []}
    with tempfile.TemporaryDirectory() as tmp:
        built = {}
        for source, model in MODELS:
            started = time.perf_counter()
            built[model] = build([source], model, tmp)
            seconds = time.perf_counter() - started
            results["build_seconds"][model] = round(seconds, 3)
            results["summary"].append(f"build {model}: {seconds:.2f} s")
        for model in ("PitchTest.Axis", "StabilizedPlatform.Systems.PitchAxis"):
            path = built[model]
            ours_raw = _cs_loop(path, STEPS, STEP)
            ours_fmpy = _fmpy_cs(path, STEPS, STEP)
            cvode = _fmpy_me_cvode(path, STEPS, STEP)
            results[model] = {
                "cs_step_raw_loop_us": ours_raw * 1e6,
                "cs_step_via_simulate_fmu_us": ours_fmpy * 1e6,
                "fmpy_me_cvode_step_us": cvode * 1e6,
                "ratio_cs_raw_over_fmpy_me_cvode": ours_raw / cvode,
                "ratio_cs_simulate_fmu_over_fmpy_me_cvode": ours_fmpy / cvode,
            }
            results["summary"].append(
                f"{model}: CS step {ours_raw * 1e6:.1f} µs (raw loop), {ours_fmpy * 1e6:.1f} µs (simulate_fmu); "
                f"fmpy ME+CVode {cvode * 1e6:.1f} µs per {STEP * 1e3:g} ms step; ratio raw/CVode = {ours_raw / cvode:.2f}, "
                f"simulate_fmu CS/ME = {ours_fmpy / cvode:.2f}")
        results["build_cache"] = cache = _build_cache(Path(tmp))
        for model, r in cache.items():
            results["summary"].append(f"build {model}: {fmt(r['cold'], 2)} s with the runtime compiled, "
                                      f"{fmt(r['warm'], 2)} s from the cache (ratio {fmt(r['ratio'], 2)})")
        write_block(DOC, "build-cache", _cache_block(cache))
        # A stiff variant: 1 µH armature inductance (current 1e5 times faster than the frame);
        # the runtime detects it and switches from Dormand-Prince to the Rosenbrock method.
        stiff = _cs_loop(built["PitchTest.Axis"], 200, STEP, {"motor.L": 1e-6, "V": 2.0})
        results["stiff_cs_step_us"] = stiff * 1e6
        results["summary"].append(f"PitchTest.Axis with motor.L = 1 µH (stiff): CS step {stiff * 1e6:.1f} µs "
                                  f"({stiff / results['PitchTest.Axis']['cs_step_raw_loop_us'] * 1e6:.1f}× the non-stiff step)")
    return results
