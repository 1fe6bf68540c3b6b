"""Study functions for sweeps of the levelling loop (``run = "experiments.levelling_sweep:levelling_run"``).

A filter block needs a model (an identified ARIMA state space), which a scenario file cannot hold,
so filtered levelling runs are swept through this function: it identifies the 50 Hz filter model
once per process from a static record (as :func:`experiments.levelling.static_experiment` does),
then runs one levelling case of :mod:`experiments.levelling` with the swept forgetting factor and
turbulence severity, and returns the study's transient numbers.
"""

from __future__ import annotations

import functools
from typing import Any

from experiments import levelling

__all__ = ["levelling_run"]


@functools.lru_cache(maxsize=4)
def _filter_model(static_duration: float, model_seed: int):
    """The 50 Hz filter model identified from an in-flight static record (cached per process)."""
    config = levelling.Config(static_duration=static_duration, average=2.0, fit_samples=int(static_duration * 25))
    static, _ = levelling.static_experiment(levelling.load_base_scenario(), config, model_seed)
    return levelling.filter_model(static)


def levelling_run(params: dict[str, Any], seed: int) -> dict[str, float]:
    """One levelling run from ``phi0_deg`` with ``variant`` closing the loop.

    Parameters
    ----------
    params : dict
        ``variant`` ("raw", "sage-husa", "adaptive"), ``b`` (nominal forgetting factor of the filter),
        ``W20`` (wind speed at 20 ft, m/s: 7.7 light, 15.4 moderate, 23.1 severe turbulence),
        ``phi0_deg``, ``duration`` and ``window`` (s, the transient window from t = 0), and for
        the filter model ``static_duration`` (s) and ``model_seed``.
    seed : int
        Seed of the run.

    Returns
    -------
    dict
        :func:`experiments.levelling.transient_metrics` (``mse``, ``vibration``, ``final_max_abs``,
        ...), booleans as 0/1, in degrees.
    """
    variant = params["variant"]
    model = _filter_model(float(params["static_duration"]), int(params["model_seed"])) if variant != "raw" else None
    sc = levelling.configure(levelling.load_base_scenario(), phi0_deg=float(params["phi0_deg"]), variant=variant,
                             model=model)
    sc["slaves"]["aircraft"].setdefault("parameters", {})["W20"] = float(params["W20"])
    if variant != "raw":
        sc["slaves"]["sensor"]["parameters"]["b"] = float(params["b"])
    df = levelling.simulate(sc, stop_time=float(params["duration"]), seed=seed, label=f"{variant} sweep run")
    return {k: float(v) for k, v in levelling.transient_metrics(df, float(params["window"])).items()}
