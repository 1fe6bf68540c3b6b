"""Study configurations: the paper's lab bench and the simulated aircraft, as scenario dicts.

Both start from ``experiments/scenarios/levelling.toml`` (PitchAxis + AircraftDisturbance FMUs at
1 kHz, seeded noise). :func:`scenario` turns it into one case, with the nested-loop controller
(:class:`cosim.blocks.nested.NestedLoopController`) and the gains of :mod:`experiments.design`:

- ``"flight"``: the scenario as it is (Dryden turbulence, propeller vibration, the library's
  accelerometer), the set-up of :mod:`experiments.levelling`.
- ``"bench"``: the paper's set-up (a prototype standing still on a lab bench, DC supply, no
  aircraft, no engine). The AircraftDisturbance slave is removed, so the base inputs stay 0; the
  accelerometer is calibrated with FMU parameters only (:data:`BENCH_ACCELEROMETER`) so that the
  raw static 1σ of the 50 Hz angle is the paper's 0.0195°; and its white noise follows the
  time-varying level :data:`NOISE_PROFILE` through scheduled events on the master's noise block
  (the paper: the measurement noise "varies as time passes").

The accelerometer angle reaches the controller through the 50 Hz integrate-and-dump converter
``adc`` (:class:`experiments.blocks.AveragingADC`, degrees), raw or through a filter block.
"""

from __future__ import annotations

import copy
import math
import tomllib
from dataclasses import dataclass
from pathlib import Path

from experiments.errors import StudyError

__all__ = ["Config", "FULL", "QUICK", "CONFIGS", "ARMS", "SAMPLE_RATE", "SCENARIO", "BENCH_ACCELEROMETER", "BENCH_STATIC_SIGMA",
           "BENCH_DRIFT_SIGMA", "NOISE_PROFILE", "NOISE_SEGMENT", "load_base_scenario", "scenario",
           "static_scenario", "noise_events", "noise_scale", "add_adc", "close_loop", "FIXTURE_GAINS"]

SCENARIO = Path(__file__).resolve().parent / "scenarios" / "levelling.toml"

#: The configurations :func:`scenario` knows.
CONFIGS = ("bench", "flight")
#: What closes the position loop: the converter's output, or a filter block behind it.
ARMS = ("raw", "sage_husa", "adaptive")
_FILTER_BLOCK = {"sage_husa": "estimator.blocks.SageHusaBlock", "adaptive": "estimator.blocks.AdaptiveKalmanBlock"}

#: Sample rate of the accelerometer read-out and of the filters, Hz (the paper's).
SAMPLE_RATE = 50.0
_G = 9.80665

#: The paper's raw static error of the 50 Hz accelerometer angle, degrees (1σ).
BENCH_STATIC_SIGMA = 0.0195
#: The part of it that is slow drift (the bias random walk, σ about the mean over one hour), degrees.
#: Chosen at 26 % of the total, a little under the paper's filtered 0.0052–0.0057°: a filter of
#: an ARIMA model removes the white part and passes the drift, which is what its 1σ then measures.
BENCH_DRIFT_SIGMA = 0.0050
#: Time-varying measurement-noise level: the white noise of the accelerometer is multiplied by
#: these factors in turn, each held :data:`NOISE_SEGMENT` seconds and repeated; normalised to a
#: mean square of 1, so the long-run white-noise variance is the calibrated one.
_LEVELS = (1.0, 1.6, 0.6, 1.3, 0.8, 1.4)
NOISE_PROFILE = tuple(v / math.sqrt(sum(x * x for x in _LEVELS) / len(_LEVELS)) for v in _LEVELS)
NOISE_SEGMENT = 60.0
#: Fixture of the in-flight static record: a stiff PID on the true attitude (about 17 rad/s, damping
#: 0.7 with J = 2 kg m2 and k_t/R = 0.3 N m/V).
FIXTURE_GAINS = {"kp": 2000.0, "ki": 1000.0, "kd": 160.0}
_REFERENCE_DURATION = 3600.0


@dataclass(frozen=True)
class Config:
    """Durations and sizes of one study configuration.

    Attributes
    ----------
    static_duration : float
        Length of the static record, s (the paper: 3600).
    average : float
        Block-averaging window of the identification, s (the paper: 10).
    fit_samples : int
        50 Hz samples the filter model is fitted on (the start of the static record).
    burn_in : float
        Filter start-up excluded from the static statistics, s.
    levelling_duration : float
        Length of each dynamic levelling run, s.
    transient_window : float
        Window of the transient MSE from t = 0, s (the paper: 10).
    steady_duration, steady_start : float
        Length of each steady-precision run and start of its statistics window, s.
    """

    static_duration: float = 3600.0
    average: float = 10.0
    fit_samples: int = 30000
    burn_in: float = 10.0
    levelling_duration: float = 30.0
    transient_window: float = 10.0
    steady_duration: float = 120.0
    steady_start: float = 20.0


FULL = Config()
QUICK = Config(static_duration=600.0, fit_samples=15000, levelling_duration=20.0, steady_duration=60.0)


def _bench_accelerometer() -> dict:
    """Accelerometer parameters of the bench (the 4001A data sheet is not available to us).

    At level the x axis reads :math:`g\\sin\\theta + b_x + N n/\\sqrt h`, so the angle error is
    the force error over :math:`g`. White part: a 50 Hz conversion averages held samples to
    :math:`\\sigma = N/\\sqrt{T}` with :math:`T = 20` ms, whatever the step, so
    :math:`N = g\\,\\sigma_w\\sqrt T`. Drift: a random walk :math:`K_b\\sqrt t` has the expected
    variance :math:`K_b^2 T_r/6` about its mean over a record of :math:`T_r = 1` h.
    """
    white = math.sqrt(BENCH_STATIC_SIGMA ** 2 - BENCH_DRIFT_SIGMA ** 2)
    return {"acc.N": _G * math.radians(white) * math.sqrt(1.0 / SAMPLE_RATE),
            "acc.K_b": _G * math.radians(BENCH_DRIFT_SIGMA) * math.sqrt(6.0 / _REFERENCE_DURATION)}


#: PitchAxis parameters of the bench accelerometer: N = 4.5e-4 m/s²/√Hz (two-sided; 65 µg/√Hz
#: one-sided), K_b = 3.5e-5 m/s²/√s.
BENCH_ACCELEROMETER = _bench_accelerometer()


def load_base_scenario(path: Path = SCENARIO) -> dict:
    """The studies' scenario as a dict, with FMU paths made absolute (so copies can be edited freely)."""
    path = Path(path)
    with path.open("rb") as f:
        data = tomllib.load(f)
    for slave in data["slaves"].values():
        if "fmu" in slave:
            slave["fmu"] = str((path.parent / slave["fmu"]).resolve())
    return data


def noise_scale(t: float) -> float:
    """The bench's white-noise factor at time ``t`` (s) of a run."""
    return NOISE_PROFILE[int(t // NOISE_SEGMENT) % len(NOISE_PROFILE)]


def noise_events(duration: float, slave: str = "acc_noise") -> list[dict]:
    """Scheduled events that set ``slave.sigma`` to :func:`noise_scale` at each segment of a run."""
    events, k = [], 1
    while k * NOISE_SEGMENT < duration:
        events.append({"time": k * NOISE_SEGMENT, "variable": f"{slave}.sigma", "value": noise_scale(k * NOISE_SEGMENT)})
        k += 1
    return events


def _copy(base: dict) -> dict:
    return copy.deepcopy(base)


def _to_bench(sc: dict, duration: float) -> None:
    """Remove the aircraft, calibrate the accelerometer, give its white noise the time profile."""
    for name in ("aircraft", "turbulence"):
        sc["slaves"].pop(name, None)
    sc["connections"] = [c for c in sc["connections"] if c["from"].split(".")[0] not in ("aircraft", "turbulence")]
    sc["outputs"]["variables"] = [v for v in sc["outputs"]["variables"] if not v.startswith("aircraft.")]
    sc["outputs"]["plot"] = [v for v in sc["outputs"].get("plot", []) if not v.startswith("aircraft.")]
    sc["slaves"]["platform"].setdefault("parameters", {}).update(BENCH_ACCELEROMETER)
    noise = sc["slaves"]["sensor_noise"]["parameters"]
    white = ["n_ax", "n_az"]
    noise["names"] = [n for n in noise["names"] if n not in white]
    sc["slaves"]["acc_noise"] = {"block": "cosim.blocks.noise.WhiteNoise",
                                 "parameters": {"sigma": NOISE_PROFILE[0], "names": white}}
    for c in sc["connections"]:
        if c["from"] in (f"sensor_noise.{n}" for n in white):
            c["from"] = "acc_noise." + c["from"].split(".")[1]
    sc["events"] = [*sc.get("events", []), *noise_events(duration)]


def _check_config(config: str) -> None:
    if config not in CONFIGS:
        raise StudyError(f"unknown configuration {config!r}; valid: {', '.join(CONFIGS)}")


def add_adc(sc: dict, source: str = "theta_acc") -> None:
    """Add the 50 Hz converter ``adc`` on ``platform.<source>`` (output in degrees) and record it."""
    sc["slaves"]["adc"] = {"block": "experiments.blocks.AveragingADC", "parameters": {"period": 1.0 / SAMPLE_RATE}}
    sc["connections"].append({"from": f"platform.{source}", "to": "adc.u", "gain": math.degrees(1.0)})
    sc["outputs"]["variables"] = [*sc["outputs"]["variables"], "adc.y"]


def _nested_controller(sc: dict) -> None:
    """Replace the PID by the nested-loop controller with the designed gains (:mod:`experiments.design`).

    POS attitude, accelerometer attitude (connected by :func:`scenario`) and gyro go in, the motor
    voltage comes out; the mode starts as ``levelling`` (a scenario event may switch it).
    """
    from experiments.design import controller_gains

    sc["slaves"]["controller"] = {"block": "cosim.blocks.nested.NestedLoopController", "step_size": 0.001,
                                  "parameters": {**controller_gains(), "mode": "levelling"}}
    sc["connections"] = [c for c in sc["connections"] if not c["to"].startswith("controller.")]
    sc["connections"] += [{"from": "platform.theta_pos", "to": "controller.pos"},
                          {"from": "platform.w_gyro", "to": "controller.rate"}]
    sc["outputs"]["variables"] = [*sc["outputs"]["variables"], "platform.theta_pos", "controller.rate_command"]


def scenario(config: str, *, duration: float, phi0_deg: float = 0.0, arm: str = "raw", model=None,
             filter_options: dict | None = None, controller: dict | None = None, pos_failure_at: float | None = None,
             base: dict | None = None) -> dict:
    """One closed-loop case: the nested-loop controller with the designed gains, the accelerometer
    (raw or filtered) closing its position loop.

    Parameters
    ----------
    config : {"bench", "flight"}
        The set-up (module docstring).
    duration : float
        Length of the run, s (the bench's noise profile is scheduled over it).
    phi0_deg : float
        Initial gimbal angle, degrees.
    arm : {"raw", "sage_husa", "adaptive"}
        What closes the levelling loop: the converter ``adc`` directly, or a filter block ``sensor``
        behind it (its outputs ``sensor.*`` are recorded). The connections convert degrees to radians.
    model : StateSpace, optional
        The filter model (filter arms).
    filter_options : dict, optional
        Keyword options of the filter block (``b``, ``r_max``, ...).
    controller : dict, optional
        Controller parameters to override.
    pos_failure_at : float, optional
        Start in POS mode and switch to levelling at this time, s (a scenario event: the POS fails).
    base : dict, optional
        From :func:`load_base_scenario` (loaded when not given).

    Returns
    -------
    dict
        A scenario for :func:`cosim.simulate`.
    """
    _check_config(config)
    if arm not in ARMS:
        raise StudyError(f"unknown arm {arm!r}; valid: {', '.join(ARMS)}")
    if arm != "raw" and model is None:
        raise StudyError(f"arm {arm!r} needs a filter model")
    sc = _copy(base if base is not None else load_base_scenario())
    if config == "bench":
        _to_bench(sc, duration)
    sc["slaves"]["platform"].setdefault("parameters", {})["phi0"] = math.radians(phi0_deg)
    _nested_controller(sc)
    if controller:
        sc["slaves"]["controller"]["parameters"].update(controller)
    if pos_failure_at is not None:
        sc["slaves"]["controller"]["parameters"]["mode"] = "pos"
        sc["events"] = [*sc.get("events", []), {"time": pos_failure_at, "variable": "controller.mode",
                                                "value": "levelling"}]
    add_adc(sc)
    close_loop(sc, arm, "controller.levelling", model=model, filter_options=filter_options)
    return sc


def close_loop(sc: dict, arm: str, feedback: str, *, model=None, filter_options: dict | None = None) -> None:
    """Wire the converter ``adc.y`` (degrees) to ``feedback`` (radians): directly (``raw``) or through a filter block."""
    if arm == "raw":
        sc["connections"].append({"from": "adc.y", "to": feedback, "gain": math.radians(1.0)})
        return
    sc["slaves"]["sensor"] = {"block": _FILTER_BLOCK[arm], "parameters": {"model": model, **(filter_options or {})}}
    dt, step = getattr(model, "dt", None), sc["experiment"]["step_size"]
    if dt and round(dt * 1e9) % round(step * 1e9) == 0:
        # stepped only at its samples (the end of each period: the same instants, values and
        # results as stepping it every base step), so the master runs the steps between in C
        sc["slaves"]["sensor"]["step_size"] = dt
    sc["connections"] += [
        {"from": "adc.y", "to": "sensor.z"},
        {"from": "sensor.estimate", "to": feedback, "gain": math.radians(1.0)},
    ]
    sc["outputs"]["variables"] = [*sc["outputs"]["variables"], "sensor.*"]  # estimate, variance, r_hat, b_k, ...


def static_scenario(config: str, *, duration: float, aircraft: dict | None = None, base: dict | None = None) -> dict:
    r"""The static record of ``config``: the frame held level, the converter recording the accelerometer.

    **Bench**: no base motion, motor off, so nothing moves the frame, and the record runs with a
    20 ms step and ``h_noise`` = 20 ms: a held 20 ms sample of the white noise has the distribution
    of the converter's mean of twenty 1 ms samples (both :math:`N/\sqrt{20\,\text{ms}}`), and the
    bias random walk has the same increments at the sample instants, so one hour costs 180 000 steps
    instead of 3.6 million. **Flight**: at 1 kHz, the frame held by a stiff PID on the *true*
    attitude (:data:`FIXTURE_GAINS`), a stand-in for the paper's mechanically fixed frame (with the
    motor off the frame would follow the aircraft's pitch through friction and back EMF);
    ``aircraft`` overrides AircraftDisturbance parameters (e.g. ``W20 = 0``: no turbulence).
    """
    _check_config(config)
    sc = _copy(base if base is not None else load_base_scenario())
    if config == "bench":
        _to_bench(sc, duration)
        period = 1.0 / SAMPLE_RATE
        sc["slaves"].pop("controller")
        sc["connections"] = [c for c in sc["connections"] if "controller." not in c["from"] + c["to"]]
        sc["experiment"]["step_size"] = period
        sc["slaves"]["platform"]["parameters"].update(phi0=0.0, h_noise=period)
        sc["outputs"] = {"variables": ["platform.theta", "platform.theta_acc", "platform.phi_enc"],
                         "plot": ["platform.theta_acc"]}
    else:
        sc["slaves"]["platform"].setdefault("parameters", {})["phi0"] = 0.0
        sc["slaves"]["controller"]["parameters"].update(FIXTURE_GAINS)
        sc["connections"] = [c for c in sc["connections"] if c["to"] != "controller.measurement"]
        sc["connections"].append({"from": "platform.theta", "to": "controller.measurement"})
        if aircraft:
            sc["slaves"]["aircraft"].setdefault("parameters", {}).update(aircraft)
    add_adc(sc)
    return sc
