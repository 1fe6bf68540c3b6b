"""The paper's experiments as study functions ``fn(params, seed) -> dict[str, float]``.

Each function runs one experiment for one seed (and, for the closed-loop ones, one arm) and
returns its metrics, so the sweep engine can run every experiment × arm × seed case
(``run = "experiments.cases:levelling_case"``); called in a loop they give the same numbers.
``params`` holds the sweep's parameters and its ``[constants]``:

``config``
    ``"bench"`` or ``"flight"`` (:mod:`experiments.configs`).
``arm``
    ``"raw"``, ``"sage_husa"`` or ``"adaptive"`` (closed-loop cases).
``phi0``
    Initial gimbal angle of a levelling run, degrees.
durations
    The fields of :class:`experiments.configs.Config` (missing ones take :data:`~experiments.configs.FULL`'s).
``model``
    The filter model (:meth:`ArimaModel.to_dict`) of the closed-loop cases: identified once on a
    reference static record (``static_record(params, seed)[1]["model"]``), as the paper did.
``b``, ``r_max_relative``
    Forgetting factor and R̂ ceiling (relative to the model's R) of both filters; defaults 0.97 and 100.
``sensitivity_b``
    Static experiment: forgetting factors to filter the same record with as well (``sigma_<arm>_b<b>``).
``controller``
    Controller parameters to override (a dict).

Same seed, same numbers: the noise of every slave is derived from the seed, and the arms of one
seed see the same noise (paired).
"""

from __future__ import annotations

import contextlib
import logging
import math
import warnings
from dataclasses import asdict, fields

import numpy as np

from estimator import AdaptiveKalmanFilter, KalmanFilter, SageHusaFilter, Series, block_average, fit_arima, identify
from estimator.adaptive import R_MAX_RELATIVE
from estimator.identify import ArimaModel
from experiments import configs, design, run_metrics
from experiments.configs import FULL, SAMPLE_RATE, Config
from experiments.errors import StudyError
from experiments.runner import simulate

__all__ = ["FILTER_ORDER", "OFFLINE_FILTERS", "static_case", "static_record", "levelling_case", "steady_case",
           "levelling_record", "closed_loop_case", "pos_failure_case", "CLOSED_LOOP", "filter_model", "filter_start_r", "durations"]

log = logging.getLogger(__name__)

#: The filter model's order: ARIMA(3,1,1) of the raw series = the paper's "ARIMA(3,0,1)" of its difference.
FILTER_ORDER = (3, 1, 1)
#: The offline filters of the static experiment, by arm.
OFFLINE_FILTERS = {"sage_husa": SageHusaFilter, "adaptive": AdaptiveKalmanFilter}
_DEFAULT_B = 0.97


@contextlib.contextmanager
def _quiet(logger: str):
    """Raise ``logger``'s level to ERROR and ignore numpy's RuntimeWarnings for the block.

    The ARIMA order search fits candidates that do not all converge (some leave residuals whose
    Ljung–Box statistic divides by zero); the study reports the chosen order and its tests itself.
    """
    lg = logging.getLogger(logger)
    level = lg.level
    lg.setLevel(logging.ERROR)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            yield
    finally:
        lg.setLevel(level)


def durations(params: dict) -> Config:
    """The :class:`Config` of ``params`` (its fields, others from :data:`FULL`)."""
    names = {f.name for f in fields(Config)}
    return Config(**{**asdict(FULL), **{k: v for k, v in params.items() if k in names}})


def filter_start_r(model: ArimaModel) -> float:
    """The filters' initial R̂ (and the reference of their bounds R_min, R_max).

    The fitted measurement noise variance if it is significant (more than twice its standard
    error), else the innovation variance sigma2, as the estimator's command line does when R is not
    identified (ARMA plus white noise is an ARMA with a constrained MA; the split is often not
    identified).
    """
    se = model.bse.get("r", math.nan) if model.bse else math.nan
    if model.r > 0 and not model.r <= 2.0 * se:
        return float(model.r)
    log.warning("measurement noise variance not identified (r = %.3g, standard error %.3g); filters start "
                "from R = sigma2 = %.3g", model.r, se, model.sigma2)
    return float(model.sigma2)


def filter_model(model: dict | ArimaModel):
    """The state space the filters run on: the ARIMA model with R from :func:`filter_start_r`."""
    m = model if isinstance(model, ArimaModel) else ArimaModel.from_dict(model)
    return m.state_space(r=filter_start_r(m))


def _filter_options(params: dict, model: ArimaModel) -> dict:
    r0 = filter_start_r(model)
    return {"b": float(params.get("b", _DEFAULT_B)),
            "r_max": float(params.get("r_max_relative", R_MAX_RELATIVE)) * r0}


# ------------------------------------------------------------------------------------- 1 static

def static_record(params: dict, seed: int) -> tuple[dict, dict]:
    """Experiment 1 on the bench: record, identify, fit the filter model, filter offline.

    Returns
    -------
    metrics : dict
        ``sigma_<arm>``, ``error_sigma_<arm>`` (arm = raw, sage_husa, adaptive), ``average_sigma``,
        ``truth_sigma``, ``runs_test_u`` (of the block means), ``ident_p/d/q`` (order by BIC),
        ``filter_r``, ``ar1..3``, ``ma1``, ``b_lowered_share``, ``faded_share`` (ours), and
        ``sigma_<arm>_b<b>`` for each of ``params["sensitivity_b"]``.
    traces : dict
        ``time``, ``raw``, ``truth``, ``average`` (Series), ``filters`` (FilterResult per arm),
        ``innovations`` (fixed-R filter, for the whiteness plot), ``model`` (ArimaModel).
    """
    config = params.get("config", "bench")
    cfg = durations(params)
    sc = configs.static_scenario(config, duration=cfg.static_duration)
    df = simulate(sc, stop_time=cfg.static_duration, seed=seed, label=f"static record, seed {seed}")
    t = df.index.to_numpy()
    raw, truth = df["adc.y"].to_numpy(), df["platform.theta"].to_numpy()
    averaged = block_average(Series(raw, SAMPLE_RATE, "theta_acc [deg]", f"static record, seed {seed}"), cfg.average)
    with _quiet("estimator.identify"):  # the order search tries candidates that do not all converge
        ident = identify(averaged)
    model = fit_arima(raw[: cfg.fit_samples], FILTER_ORDER, measurement_error=True, rate=SAMPLE_RATE)
    ss = filter_model(model)
    keep = t > cfg.burn_in
    p, d, q = ident.model.order
    metrics = {"sigma_raw": float(np.std(raw[keep])), "error_sigma_raw": float(np.std(raw[keep] - truth[keep])),
               "average_sigma": float(np.std(averaged.values)), "truth_sigma": float(np.std(truth[keep])),
               "runs_test_u": float(ident.to_dict()["runs_test_u"]), "ident_p": p, "ident_d": d, "ident_q": q,
               "filter_r": float(ss.R), "sigma2": float(model.sigma2),
               **{f"ar{i + 1}": float(v) for i, v in enumerate(model.ar)}, "ma1": float(model.ma[0])}
    traces = {"time": t, "raw": raw, "truth": truth, "average": averaged, "filters": {}, "model": model}
    options = _filter_options(params, model)
    for arm, cls in OFFLINE_FILTERS.items():
        res = cls.from_model(ss, **options).filter(raw)
        metrics[f"sigma_{arm}"] = float(np.std(res.estimate[keep]))
        metrics[f"error_sigma_{arm}"] = float(np.std(res.estimate[keep] - truth[keep]))
        traces["filters"][arm] = res
    for b in params.get("sensitivity_b", ()):  # the same record filtered with other forgetting factors
        for arm, cls in OFFLINE_FILTERS.items():
            res = cls.from_model(ss, **{**options, "b": float(b)}).filter(raw)
            metrics[f"sigma_{arm}_b{float(b):g}"] = float(np.std(res.estimate[keep]))
    ours = traces["filters"]["adaptive"]
    metrics["b_lowered_share"] = float(np.mean(ours.b[keep] < options["b"]))
    metrics["faded_share"] = float(np.mean(ours.fading[keep] > 1.0))
    # one-step prediction errors of the fixed-R filter: white if the model describes the record
    traces["innovations"] = KalmanFilter.from_model(ss).filter(raw).innovation[keep]
    return metrics, traces


def static_case(params: dict, seed: int) -> dict[str, float]:
    """Experiment 1 for one seed: the metrics of :func:`static_record` (all arms filter the same record)."""
    return static_record(params, seed)[0]


# ------------------------------------------------------------------------------------- 2-4 closed loop

def levelling_record(params: dict, seed: int, *, phi0_deg: float, duration: float,
                     pos_failure_at: float | None = None):
    """One closed-loop run of ``params["arm"]`` from ``phi0_deg``; the 50 Hz record (degrees).

    The controller has the arm's designed gains (:func:`experiments.design.arm_gains`: a filtered
    arm's position loop is designed with the filter's steady lag), overridden by ``params["controller"]``.
    With ``pos_failure_at`` the run starts in POS mode and switches to levelling then.
    """
    config, arm = params.get("config", "bench"), params.get("arm", "raw")
    model = options = None
    if arm != "raw":
        if "model" not in params:
            raise StudyError(f"arm {arm!r} needs params['model'] (the ARIMA model of a static record, experiments.cases.static_record)")
        m = ArimaModel.from_dict(params["model"])
        model, options = filter_model(m), _filter_options(params, m)
    gains = design.arm_gains(arm, params.get("model"))  # the arm's own loop design
    sc = configs.scenario(config, duration=duration, phi0_deg=phi0_deg, arm=arm, model=model, filter_options=options,
                          controller={**gains, **(params.get("controller") or {})}, pos_failure_at=pos_failure_at)
    return simulate(sc, stop_time=duration, seed=seed, label=f"{config} {arm} from {phi0_deg:+g}°, seed {seed}")


def _floats(metrics: dict) -> dict[str, float]:
    return {k: float(v) for k, v in metrics.items()}


def levelling_case(params: dict, seed: int) -> dict[str, float]:
    """Experiments 2/3: levelling from ``params["phi0"]`` degrees; transient metrics (``mse`` is the paper's)."""
    cfg = durations(params)
    df = levelling_record(params, seed, phi0_deg=float(params["phi0"]), duration=cfg.levelling_duration)
    out = run_metrics.transient_metrics(df, cfg.transient_window, SAMPLE_RATE)
    out["settling_time"] = run_metrics.settling_time(df, run_metrics.LEVELLED)
    return _floats(out)


def steady_case(params: dict, seed: int) -> dict[str, float]:
    """Experiment 4: the loop started level; encoder steady precision (``encoder_sigma`` is the paper's)."""
    cfg = durations(params)
    df = levelling_record(params, seed, phi0_deg=0.0, duration=cfg.steady_duration)
    return _floats(run_metrics.steady_metrics(df, cfg.steady_start))


def pos_failure_case(params: dict, seed: int) -> dict[str, float]:
    """POS mode, the POS fails at ``params["pos_failure_at"]`` s, levelling through ``params["arm"]`` takes over.

    Metrics (degrees, rad/s): ``error_before`` and ``error_after`` (RMS of θ over the 5 s before the
    switch and the ``transient_window`` after it), ``max_after`` (largest |θ| after it),
    ``bump`` (|change of the rate command| over the 20 ms sample across the switch) and ``step_change``
    (the largest such change over the 5 s before, for scale).
    """
    cfg = durations(params)
    t_fail = float(params.get("pos_failure_at", 10.0))
    df = levelling_record(params, seed, phi0_deg=0.0, duration=t_fail + cfg.transient_window, pos_failure_at=t_fail)
    t, theta = df.index.to_numpy(), df["platform.theta"].to_numpy()
    cmd = df["controller.rate_command"].to_numpy()
    before, after = (t > t_fail - 5.0) & (t <= t_fail), t > t_fail
    k = int(np.searchsorted(t, t_fail, side="right"))
    dcmd = np.abs(np.diff(cmd))
    return _floats({"error_before": run_metrics.rms(theta[before]), "error_after": run_metrics.rms(theta[after]),
                    "max_after": float(np.max(np.abs(theta[after]))), "bump": float(dcmd[k - 1]),
                    "step_change": float(np.max(dcmd[np.flatnonzero(before[1:])]))})


#: The closed-loop experiments by name: (study function, fixed parameters).
CLOSED_LOOP = {"dynamic_minus5": (levelling_case, {"phi0": -5.0}), "dynamic_plus5": (levelling_case, {"phi0": 5.0}),
               "steady": (steady_case, {}), "pos_failure": (pos_failure_case, {})}


def closed_loop_case(params: dict, seed: int) -> dict[str, float]:
    """The closed-loop experiment ``params["experiment"]`` (a key of :data:`CLOSED_LOOP`), so one sweep runs them all."""
    name = params.get("experiment")
    if name not in CLOSED_LOOP:
        raise StudyError(f"unknown experiment {name!r}; valid: {', '.join(CLOSED_LOOP)}")
    fn, fixed = CLOSED_LOOP[name]
    return fn({**params, **fixed}, seed)
