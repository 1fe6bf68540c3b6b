"""The paper's four experiments on the paper's bench, raw vs Sage–Husa vs ours, over many seeds.

Run as ``python -m experiments.paper [--quick] [--seeds N] [--workers N] [--config bench|flight] --out DIR
[--docs DOC]`` or call :func:`run` (``--docs`` rewrites the run's section of DOC, :mod:`experiments.paper_docs`). Nothing runs at import. Per seed (the arms of a seed share its noise):

1. **Static** (:func:`experiments.cases.static_case`): the frame level and uncontrolled, the 50 Hz
   accelerometer angle recorded (1 h; quick 10 min), averaged per 10 s, runs test and ARIMA
   identification; both filters run offline on the record with the ARIMA(3,1,1) + white-noise
   model fitted to it.
2. / 3. **Dynamic levelling** from −5° / +5° (:func:`experiments.cases.levelling_case`): the raw
   or filtered angle closes the position loop; RMS of (feedback − θ) over the first 10 s.
4. **Steady precision** (:func:`experiments.cases.steady_case`): encoder 1σ of the level loop.

Beyond the paper: the filters' sensitivity to b and to the R̂ ceiling, and a POS failure
(:func:`experiments.cases.pos_failure_case`: POS mode, the POS fails at 10 s, the levelling
mode takes over through each arm; attitude error through the switch).

The closed-loop cases use the filter model of the first seed's static record, as the paper
identified its model once. Writes ``report.md``, ``summary.json``, ``runs_*.csv`` (every run) and
PNG figures like the paper's Figures 4–8.
"""

from __future__ import annotations

import argparse
import logging
import sys
import time
from dataclasses import asdict
from pathlib import Path

import pandas as pd
from tqdm import tqdm

from experiments import cases, configs
from experiments.configs import ARMS, FULL, QUICK, Config
from experiments.errors import StudyError
from experiments.montecarlo import cluster, interval, paired, run_cases
from experiments.runner import run_cli, write_json

__all__ = ["PAPER", "EXPERIMENTS", "run", "main", "summarise"]

log = logging.getLogger(__name__)

#: The paper's figures (Li et al., Trans. Inst. Meas. Control, doi:10.1177/0142331212457976), degrees.
PAPER = {
    "static": {"raw": 0.0195, "sage_husa": 0.0057, "adaptive": 0.0052},
    "dynamic_minus5": {"raw": 0.4697, "sage_husa": 0.1792, "adaptive": 0.1647},
    "dynamic_plus5": {"raw": 0.5511, "sage_husa": 0.2846, "adaptive": 0.2733},
    "steady": {"raw": 0.1297, "sage_husa": 0.0852, "adaptive": 0.0669},
    "runs_test_u": -13.3149,
}

#: Closed-loop experiment → the metric the paper reports (:data:`experiments.cases.CLOSED_LOOP` runs them).
EXPERIMENTS = {"dynamic_minus5": "mse", "dynamic_plus5": "mse", "steady": "encoder_sigma"}
#: Seeds of the full and quick runs (at least 20 and 5, as the issue asks).
FULL_SEEDS, QUICK_SEEDS = 20, 5
#: The paired differences reported: ours − Sage–Husa, ours − raw.
PAIRS = (("adaptive", "sage_husa"), ("adaptive", "raw"))
#: Forgetting factors of the sensitivity study (the usual range 0.95–0.99), both filters, and its seeds.
SENSITIVITY_B = (0.95, 0.97, 0.99)
#: R̂ ceilings (relative to the model's R) of the levelling sensitivity: 2 is nearly a fixed-R Kalman filter.
SENSITIVITY_R_MAX = (2.0, 10.0, 100.0)
SENSITIVITY_SEEDS = 5
#: The POS fails at this time of its run, s (POS mode before, levelling after).
POS_FAILURE_AT = 10.0
POS_METRICS = ("error_before", "error_after", "max_after", "bump", "step_change")


def static_long(table: pd.DataFrame) -> pd.DataFrame:
    """The static runs table (one row per seed, ``sigma_<arm>`` columns) in long form (one row per seed × arm)."""
    rows = [{"seed": r.seed, "arm": arm, "sigma": getattr(r, f"sigma_{arm}"),
             "error_sigma": getattr(r, f"error_sigma_{arm}")} for r in table.itertuples() for arm in ARMS]
    return pd.DataFrame(rows)


def _experiment_summary(long: pd.DataFrame, metric: str, paper: dict) -> dict:
    out = {}
    for arm in ARMS:
        rows = long[long["arm"] == arm]
        out[arm] = {**interval(rows[metric]), "paper": paper[arm]}
        has = [c for c in rows if rows[c].notna().all()]  # one runs table holds every experiment's columns
        for flag in ("diverged", "levelled"):  # counts of runs (levelled: levelling runs only)
            if flag in has:
                out[arm][flag] = int(rows[flag].sum())
        for name in ("final_mean", "final_max_abs"):
            if name in has:
                out[arm][name] = interval(rows[name])
    out["paired"] = {f"{a}-{b}": paired(long, metric, a, b) for a, b in PAIRS}
    return out


def summarise(static: pd.DataFrame, closed: dict[str, pd.DataFrame], *, config: str, seeds: int) -> dict:
    """The numbers of ``summary.json`` from the runs tables."""
    summary = {"config": config, "seeds": seeds, "static": _experiment_summary(static_long(static), "sigma", PAPER["static"])}
    summary["static"]["runs_test_u"] = {**interval(static["runs_test_u"]), "paper": PAPER["runs_test_u"]}
    summary["static"]["identified_orders"] = {
        f"({p:.0f},{d:.0f},{q:.0f})": int(n)
        for (p, d, q), n in static.groupby(["ident_p", "ident_d", "ident_q"]).size().items()}
    for name, metric in EXPERIMENTS.items():
        summary[name] = _experiment_summary(closed[name], metric, PAPER[name])
    return summary


def _sensitivity(sweep, static: pd.DataFrame, closed_base: dict, seeds: list[int]) -> pd.DataFrame:
    """Both filters over :data:`SENSITIVITY_B` (static 1σ of every seed's record, filtered again; levelling from
    −5° over ``seeds``) and over :data:`SENSITIVITY_R_MAX` (levelling); ``sweep`` runs one sweep."""
    filters = ["sage_husa", "adaptive"]
    rows = [{"experiment": "static", "parameter": "b", "value": b, "arm": arm, "seed": r["seed"],
             "metric": r[f"sigma_{arm}_b{b:g}"], "diverged": 0.0}
            for _, r in static.iterrows() for arm in filters for b in SENSITIVITY_B]
    for parameter, values in (("b", SENSITIVITY_B), ("r_max_relative", SENSITIVITY_R_MAX)):
        closed = sweep("experiments.cases:closed_loop_case",
                       {"experiment": ["dynamic_minus5"], "arm": filters, parameter: list(values)},
                       seeds, closed_base, f"sensitivity_{parameter}")
        rows += [{"experiment": "dynamic_minus5", "parameter": parameter, "value": r[parameter], "arm": r["arm"],
                  "seed": r["seed"], "metric": r["mse"], "diverged": r["diverged"]} for _, r in closed.iterrows()]
    return pd.DataFrame(rows)


def summarise_sensitivity(table: pd.DataFrame) -> dict:
    """``{parameter: {experiment: {arm: {value: interval + diverged count}}}}`` of the sensitivity runs."""
    out: dict = {}
    for (parameter, experiment, arm, value), rows in table.groupby(["parameter", "experiment", "arm", "value"]):
        out.setdefault(parameter, {}).setdefault(experiment, {}).setdefault(arm, {})[f"{value:g}"] = {
            **interval(rows["metric"]), "diverged": int(rows["diverged"].sum())}
    return out


def _loop_numbers(d) -> dict:
    return {"crossover_hz": d.crossover_hz, "phase_margin_deg": d.phase_margin_deg, "gain_margin_db": d.gain_margin_db,
            "settling_time_s": d.settling_time_s, "gains": {k: float(v) for k, v in d.gains().items()}}


def design_summary(model: dict) -> dict:
    """The loop design's numbers: the raw loop's (top-level keys), the raw loop's margins with the filter model's
    steady-state lag added (``with_filter_lag``), and each arm's own design (``arms``; the filtered arms share one)."""
    from experiments import design

    d, systems = design.design()
    lag = design.filter_margins(d, systems, {"kalman": cases.filter_model(model)})["kalman"]
    arms = design.arm_designs(model)
    return {"phase_margin_deg": d.phase_margin_deg, "gain_margin_db": d.gain_margin_db,
            "crossover_hz": d.crossover_hz, "settling_time_s": d.settling_time_s,
            "rate_loop": {"phase_margin_deg": d.rate_phase_margin_deg, "gain_margin_db": d.rate_gain_margin_db,
                          "crossover_hz": d.rate_crossover_hz},
            "gains": {k: float(v) for k, v in d.gains().items()}, "targets": d.targets,
            "with_filter_lag": lag, "min_pi_lag_deg": design.MIN_PI_LAG_DEG,
            "arms": {arm: {**_loop_numbers(a), "filter_lag": a.filtered,
                           "shared_with": [b for b in arms if b != arm and arms[b] is a]} for arm, a in arms.items()}}


def run(out: Path, *, quick: bool = False, seeds: int | None = None, config: str = "bench",
        durations: Config | None = None, workers: int | None = None, progress: bool = True,
        show_plot: bool = False) -> dict:
    """Run the study and write ``report.md``, ``summary.json``, the runs tables and the figures to ``out``.

    Parameters
    ----------
    out : Path
        Output folder (created).
    quick : bool
        :data:`~experiments.configs.QUICK` durations and :data:`QUICK_SEEDS` seeds.
    seeds : int, optional
        Number of seeds (0, 1, ..., seeds − 1); default 20 (quick 5).
    config : {"bench", "flight"}
        The set-up (:mod:`experiments.configs`).
    durations : Config, optional
        Overrides ``quick``'s durations (tests use very short ones).
    workers : int, optional
        Worker processes of the sweep engine's dask LocalCluster (default: one per CPU).
    progress : bool
        Progress bars on stderr.
    show_plot : bool
        Also show the figures.

    Returns
    -------
    dict
        The contents of ``summary.json``.
    """
    from experiments import paper_report

    if config not in configs.CONFIGS:
        raise StudyError(f"unknown configuration {config!r}; valid: {', '.join(configs.CONFIGS)}")
    cfg = durations or (QUICK if quick else FULL)
    n = seeds or (QUICK_SEEDS if quick else FULL_SEEDS)
    if n < 2:
        raise StudyError(f"--seeds must be at least 2 for an interval, got {n}")
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    started = time.perf_counter()
    base = {"config": config, **asdict(cfg), "sensitivity_b": list(SENSITIVITY_B)}
    seed_list = list(range(n))
    sweeps = out / "sweeps"
    # seed 0's record here (its traces make the figures, its model is the closed-loop filter model)
    with tqdm(total=1, desc=f"static record, seed {seed_list[0]} (filter model)", disable=not progress) as bar:
        _, static_traces = cases.static_record(base, seed_list[0])
        bar.update()
    model = static_traces["model"].to_dict()
    closed_base = {**base, "model": model}
    with cluster(workers) as address:
        def sweep(fn, parameters, seeds, constants, name):
            return run_cases(fn, parameters, seeds, constants=constants, name=name, out=sweeps, scheduler=address,
                             progress=progress)

        static = sweep("experiments.cases:static_case", {}, seed_list, base, "static")
        runs = sweep("experiments.cases:closed_loop_case", {"experiment": list(EXPERIMENTS), "arm": list(ARMS)},
                     seed_list, closed_base, "closed_loop")
        sensitivity = _sensitivity(sweep, static, closed_base, seed_list[:SENSITIVITY_SEEDS])
        pos = sweep("experiments.cases:closed_loop_case", {"experiment": ["pos_failure"], "arm": list(ARMS)}, seed_list,
                    {**closed_base, "pos_failure_at": POS_FAILURE_AT}, "pos_failure")
    static.to_csv(out / "runs_static.csv", index=False)
    closed = {}
    for name in EXPERIMENTS:
        closed[name] = runs[runs["experiment"] == name].reset_index(drop=True)
        closed[name].to_csv(out / f"runs_{name}.csv", index=False)
    sensitivity.to_csv(out / "runs_sensitivity.csv", index=False)
    pos.to_csv(out / "runs_pos_failure.csv", index=False)
    summary = summarise(static, closed, config=config, seeds=n)
    summary["sensitivity"] = summarise_sensitivity(sensitivity)
    summary["pos_failure"] = {"at_s": POS_FAILURE_AT, **{arm: {m: interval(pos.loc[pos["arm"] == arm, m]) for m in POS_METRICS}
                                                         for arm in ARMS}}
    summary["design"] = design_summary(model)
    summary["durations"] = asdict(cfg)
    summary["model"] = model
    if config == "bench":
        summary["bench_accelerometer"] = configs.BENCH_ACCELEROMETER
        summary["noise_profile"] = {"levels": list(configs.NOISE_PROFILE), "segment_s": configs.NOISE_SEGMENT}
    figures = paper_report.figures(out, base, model, static_traces, seed_list[0], show=show_plot, progress=progress)
    summary["figures"] = [p.name for p in figures]
    summary["why"] = paper_report.why(summary, static, closed)
    summary["wall_time"] = time.perf_counter() - started
    write_json(out / "summary.json", summary)
    paper_report.write_markdown(out / "report.md", summary)
    log.info("study done in %.1f s: %s", summary["wall_time"], out / "report.md")
    return summary




def main(argv: list[str] | None = None) -> int:
    """Command line (see the module docstring)."""
    parser = argparse.ArgumentParser(prog="python -m experiments.paper", description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, required=True, help="output folder")
    parser.add_argument("--quick", action="store_true", help="10-minute static record, shorter runs, 5 seeds")
    parser.add_argument("--seeds", type=int, default=None, help=f"number of seeds (default {FULL_SEEDS}, quick {QUICK_SEEDS})")
    parser.add_argument("--workers", type=int, default=None, help="parallel workers (sweep engine)")
    parser.add_argument("--config", default="bench", choices=configs.CONFIGS,
                        help="bench (the paper's set-up, default) or flight (the simulated aircraft)")
    parser.add_argument("--docs", type=Path, default=None,
                        help="also rewrite this document's <!-- paper:CONFIG --> section (experiments.paper_docs)")
    args = parser.parse_args(argv)

    def study() -> dict:
        summary = run(args.out, quick=args.quick, seeds=args.seeds, config=args.config, workers=args.workers)
        if args.docs is not None:
            from experiments import paper_docs

            paper_docs.update(args.out, args.docs)
        return summary

    return run_cli(study, args.out)


if __name__ == "__main__":
    sys.exit(main())
