"""The levelling study: the paper's four experiments on the simulated pitch axis, raw vs SH-AKF vs our AKF.

Run as ``python -m experiments.levelling --out DIR [--quick] [--seed N]``, or call :func:`run`.
Nothing runs at import. The scenario is ``experiments/scenarios/levelling.toml`` (PitchAxis +
AircraftDisturbance FMUs at 1 kHz, a PID position loop, seeded noise); each case edits a copy:

1. **Static** (accelerometer model validation), twice: **in flight** (Dryden turbulence and
   propeller vibration) and **on the ground** (:data:`GROUND`: no turbulence, engine running, so
   vibration only — the closest we get to the paper's bench). The frame is held level by a stiff
   PID on the *true* attitude (a fixture: with the motor off the frame follows the aircraft's pitch
   through bearing friction and back EMF, and a loop on the encoder locks it to the aircraft, so
   neither keeps it level in flight). The accelerometer angle is recorded at 50 Hz, averaged per
   ``average`` seconds, tested (runs test, ADF, KPSS) and identified (ARIMA by BIC); the filter
   model, ARIMA(3,1,1) plus white measurement noise (the paper's model), is fitted on the 50 Hz
   record, and the 50 Hz record is filtered by Sage–Husa and by our adaptive filter. The in-flight
   model is the one the closed-loop experiments use.
2. / 3. **Dynamic levelling** from -5° and +5° (gimbal angle ``phi0``, POS absent): the
   accelerometer angle, sampled and held at 50 Hz (raw) or filtered at 50 Hz, closes the loop.
4. **Steady precision**: the same loop started level; the frame error over a steady window.

All definitions of the reported numbers are in :data:`DEFINITIONS` (also written to the report).
"""

from __future__ import annotations

import argparse
import copy
import logging
import math
import sys
import time
from dataclasses import asdict
from pathlib import Path

import numpy as np
import pandas as pd

from estimator import AdaptiveKalmanFilter, KalmanFilter, SageHusaFilter, Series, block_average, fit_arima, identify
from estimator.identify import ArimaModel, min_samples
from experiments.cases import filter_start_r
from experiments.configs import (FIXTURE_GAINS, FULL, QUICK, SAMPLE_RATE, Config, add_adc, close_loop,
                                 load_base_scenario, static_scenario)
from experiments.run_metrics import DEFINITIONS, steady_metrics, transient_metrics
from experiments.paper import PAPER as _PAPER
from experiments.runner import simulate as _simulate
from experiments.runner import write_json

__all__ = ["Config", "FULL", "QUICK", "VARIANTS", "PAPER", "DEFINITIONS", "GROUND", "run", "main",
           "load_base_scenario", "configure", "static_experiment", "levelling_case", "steady_case", "filter_model",
           "filter_start_r"]

log = logging.getLogger(__name__)


#: The filter model's order: ARIMA(3,1,1) of the raw series = the paper's "ARIMA(3,0,1)" of its difference.
FILTER_ORDER = (3, 1, 1)
#: Initial gimbal angles of the dynamic levelling runs, degrees.
LEVEL_FROM = (-5.0, 5.0)
#: Aircraft parameters of the on-ground static record: wind at 20 ft zero, so every Dryden gust
#: intensity (sigma_w = 0.1 W20, sigma_u,v from sigma_w) is zero; the propeller vibration stays on.
GROUND = {"W20": 0.0}
#: The two static records: in flight (the scenario as it is) and on the ground (:data:`GROUND`).
STATIC_CASES = {"static": {}, "static_ground": GROUND}

VARIANTS = ("raw", "sage-husa", "adaptive")
_OFFLINE_FILTER = {"sage-husa": SageHusaFilter, "adaptive": AdaptiveKalmanFilter}

#: The paper's figures (:data:`experiments.paper.PAPER`) under this study's keys and arm names.
PAPER = {key: {arm.replace("_", "-"): v for arm, v in _PAPER[src].items()} for key, src in
         (("static", "static"), ("level_from_-5", "dynamic_minus5"), ("level_from_+5", "dynamic_plus5"),
          ("steady", "steady"))} | {"runs_test_u": _PAPER["runs_test_u"]}





# --------------------------------------------------------------------------------------------- scenario



def configure(base: dict, *, phi0_deg: float, source: str = "theta_acc", variant: str = "raw",
              model=None, gains: dict | None = None) -> dict:
    """A copy of ``base`` for one case.

    Parameters
    ----------
    base : dict
        From :func:`load_base_scenario`.
    phi0_deg : float
        Initial gimbal angle, degrees.
    source : str
        Platform output that closes the position loop (``theta_acc``, or ``theta`` for the fixture).
    variant : {"raw", "sage-husa", "adaptive"}
        What closes the loop: the 50 Hz converter ``adc`` (:class:`~experiments.blocks.AveragingADC`
        on ``platform.<source>``, in degrees, the filter model's unit) directly, or a filter block
        ``sensor`` behind it. The connections convert rad ↔ deg.
    model : StateSpace, optional
        The filter model (filter variants).
    gains : dict, optional
        Controller parameters to override.
    """
    sc = copy.deepcopy({k: v for k, v in base.items() if k != "slaves"})
    sc["slaves"] = {name: copy.deepcopy(s) for name, s in base["slaves"].items()}
    sc["slaves"]["platform"].setdefault("parameters", {})["phi0"] = math.radians(phi0_deg)
    if gains:
        sc["slaves"]["controller"]["parameters"].update(gains)
    sc["connections"] = [c for c in sc["connections"] if c["to"] != "controller.measurement"]
    add_adc(sc, source)
    close_loop(sc, variant.replace("-", "_"), "controller.measurement", model=model)
    return sc


def simulate(scenario: dict, *, stop_time: float, seed: int, label: str) -> pd.DataFrame:
    """Run one case; the 50 Hz record with the initial sample dropped, angles in degrees."""
    return _simulate(scenario, stop_time=stop_time, seed=seed, label=label, sample_rate=SAMPLE_RATE)


# --------------------------------------------------------------------------------------------- experiments

def _identification_summary(ident, paper_fit: ArimaModel | None) -> dict:
    d = ident.to_dict()
    keep = ("order", "ar", "ma", "sigma2", "mean", "bic", "aic", "ljung_box", "runs_test_u", "runs_test_pvalue",
            "adf_pvalue", "kpss_pvalue", "samples", "selection")
    summary = {k: d[k] for k in keep}
    summary["difference"] = {"runs_test_u": d["stationarity"][1]["runs"]["u"] if len(d["stationarity"]) > 1
                             else None}
    if paper_fit is not None:
        summary["paper_order_fit"] = {"order": list(paper_fit.order), "ar": paper_fit.ar, "ma": paper_fit.ma,
                                      "bic": paper_fit.bic, "ljung_box": paper_fit.ljung_box}
    return summary


def _fit_paper_order(y: np.ndarray, rate: float) -> ArimaModel | None:
    if y.size < min_samples(FILTER_ORDER):
        log.info("%d averaged samples: too few to fit ARIMA%s", y.size, FILTER_ORDER)
        return None
    return fit_arima(y, FILTER_ORDER, rate=rate)


def static_experiment(base: dict, config: Config, seed: int, aircraft: dict | None = None) -> tuple[dict, dict]:
    """Experiment 1: record, identify, fit the 50 Hz filter model, filter offline.

    Parameters
    ----------
    base, config, seed
        Scenario, durations, seed.
    aircraft : dict, optional
        AircraftDisturbance parameters to override (:data:`GROUND` for the on-ground record).

    Returns
    -------
    summary : dict
        Numbers for the report (JSON-serializable), including ``model`` (the 50 Hz filter model).
    traces : dict
        Arrays for the plots: ``time``, ``raw``, ``truth``, ``average`` (Series), per-filter results,
        the model's standardised innovations.
    """
    sc = static_scenario("flight", duration=config.static_duration, aircraft=aircraft, base=base)
    label = "static record" + (f" {aircraft}" if aircraft else "")
    df = simulate(sc, stop_time=config.static_duration, seed=seed, label=label)
    t = df.index.to_numpy()
    raw, truth = df["adc.y"].to_numpy(), df["platform.theta"].to_numpy()
    series = Series(raw, SAMPLE_RATE, "theta_acc [deg]", "static record")
    averaged = block_average(series, config.average)
    ident = identify(averaged)
    log.info("%s, averaged: runs test U = %.3f, identified ARIMA%s", label, ident.to_dict()["runs_test_u"],
             ident.model.order)
    model = fit_arima(raw[: config.fit_samples], FILTER_ORDER, measurement_error=True, rate=SAMPLE_RATE)
    log.info("50 Hz filter model ARIMA%s: ar %s ma %s sigma2 %.3g r %.3g", model.order,
             np.round(model.ar, 4).tolist(), np.round(model.ma, 4).tolist(), model.sigma2, model.r)
    r0 = filter_start_r(model)
    ss = model.state_space(r=r0)
    keep = t > config.burn_in
    summary = {
        "duration": config.static_duration,
        "aircraft": dict(aircraft or {}),
        "identification": _identification_summary(ident, _fit_paper_order(averaged.values, averaged.rate)),
        "model": model.to_dict(),
        "filter_r": r0,
        "r_identified": bool(r0 == model.r),
        "average_sigma": float(np.std(averaged.values)),
        "truth_sigma": float(np.std(truth[keep])),
        "sigma": {"raw": float(np.std(raw[keep]))},
        "error_sigma": {"raw": float(np.std(raw[keep] - truth[keep]))},
    }
    traces = {"time": t, "raw": raw, "truth": truth, "average": averaged, "filters": {}}
    for name, cls in _OFFLINE_FILTER.items():
        res = cls.from_model(ss).filter(raw)
        summary["sigma"][name] = float(np.std(res.estimate[keep]))
        summary["error_sigma"][name] = float(np.std(res.estimate[keep] - truth[keep]))
        summary.setdefault("b_lowered_share", {})[name] = float(np.mean(res.b[keep] < res.b[keep].max()))
        summary.setdefault("faded_share", {})[name] = float(np.mean(res.fading[keep] > 1.0))
        traces["filters"][name] = res
    # one-step prediction errors of the fixed-R filter: white if the model describes the record
    traces["innovations"] = KalmanFilter.from_model(ss).filter(raw).innovation[keep]
    return summary, traces




def filter_model(static: dict):
    """The filter model of a static summary: its ARIMA state space with R = ``filter_r``."""
    return ArimaModel.from_dict(static["model"]).state_space(r=static["filter_r"])


def _case_label(variant: str, phi0: float) -> str:
    return f"{variant}, from {phi0:+g}°"


def levelling_case(base: dict, model, variant: str, phi0_deg: float, duration: float, seed: int) -> pd.DataFrame:
    """One closed-loop run with the accelerometer (through ``variant``) closing the position loop."""
    sc = configure(base, phi0_deg=phi0_deg, variant=variant, model=model)
    return simulate(sc, stop_time=duration, seed=seed, label=_case_label(variant, phi0_deg))






def steady_case(base: dict, model, variant: str, duration: float, seed: int) -> pd.DataFrame:
    """Experiment 4: the loop on the accelerometer started level."""
    return levelling_case(base, model, variant, 0.0, duration, seed)




def closed_loop_experiments(base: dict, ss, config: Config, seed: int, *, variants=VARIANTS) -> tuple[dict, dict]:
    """Experiments 2–4 for each of ``variants``; returns the numbers and the recorded runs."""
    numbers, runs = {}, {}
    for phi0 in LEVEL_FROM:
        key = f"level_from_{phi0:+g}"
        numbers[key], runs[key] = {}, {}
        for variant in variants:
            df = levelling_case(base, ss, variant, phi0, config.levelling_duration, seed)
            numbers[key][variant] = transient_metrics(df, config.transient_window, SAMPLE_RATE)
            runs[key][variant] = df
    numbers["steady"], runs["steady"] = {}, {}
    for variant in variants:
        df = steady_case(base, ss, variant, config.steady_duration, seed)
        numbers["steady"][variant] = steady_metrics(df, config.steady_start)
        runs["steady"][variant] = df
    return numbers, runs


# --------------------------------------------------------------------------------------------- entry points

def run(out: Path, *, quick: bool = False, seed: int = 2024, show_plot: bool = False,
        config: Config | None = None) -> dict:
    """Run the study and write ``report.md``, ``results.json`` and the plots to ``out``.

    Parameters
    ----------
    out : Path
        Output folder (created).
    quick : bool
        Use :data:`QUICK` (a 10-minute static record, shorter runs) instead of :data:`FULL`.
    seed : int
        Scenario seed: the same seed gives the same numbers; every case of one study shares it,
        so the variants see the same turbulence, vibration and sensor noise.
    show_plot : bool
        Also show the figures.
    config : Config, optional
        Overrides ``quick`` (tests use a very short one).

    Returns
    -------
    dict
        The contents of ``results.json``.
    """
    from experiments import report

    config = config or (QUICK if quick else FULL)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    started = time.perf_counter()
    base = load_base_scenario()
    statics, static_traces = {}, {}
    for key, aircraft in STATIC_CASES.items():
        statics[key], static_traces[key] = static_experiment(base, config, seed, aircraft)
    ss = filter_model(statics["static"])
    closed, runs = closed_loop_experiments(base, ss, config, seed)
    results = {"seed": seed, "quick": quick, "config": asdict(config), "paper": PAPER,
               "definitions": DEFINITIONS, **statics, **closed,
               "fixture_gains": FIXTURE_GAINS, "wall_time": time.perf_counter() - started}
    figures = report.plot_all(out, static_traces, runs, config, show=show_plot)
    results["figures"] = [p.name for p in figures]
    results["wall_time"] = time.perf_counter() - started
    write_json(out / "results.json", results)
    report.write_markdown(out / "report.md", results)
    log.info("study done in %.1f s: %s", results["wall_time"], out / "report.md")
    return results




def main(argv: list[str] | None = None) -> int:
    """Command line: ``python -m experiments.levelling --out DIR [--quick] [--seed N]``."""
    parser = argparse.ArgumentParser(prog="python -m experiments.levelling", description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("experiments/out/levelling"))
    parser.add_argument("--quick", action="store_true", help="10-minute static record, shorter runs")
    parser.add_argument("--seed", type=int, default=2024)
    args = parser.parse_args(argv)
    logging.basicConfig(level=logging.INFO, format="%(asctime)s %(name)s: %(message)s", datefmt="%H:%M:%S")
    results = run(args.out, quick=args.quick, seed=args.seed)
    print(f"wrote {args.out / 'report.md'} ({results['wall_time']:.0f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
