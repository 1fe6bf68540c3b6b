"""Loop design of the pitch axis with python-control: rate loop on the gyro, position loop on the accelerometer.

Run as ``python -m experiments.design --out DIR`` or call :func:`design`. Steps:

1. **Linearize** the ``PitchAxis`` FMU about level (:func:`linearize`): A, B, C, D from its
   directional derivatives (``fmi2GetDirectionalDerivative``, exact Jacobians), states
   ``i_m, frame.theta, w``, input ``u``, outputs ``w_gyro, theta_acc, theta``. Coulomb and
   Stribeck friction are set to 0 for the design model: their smoothed ``tanh`` has a slope of
   ``tau_s/w_eps`` = 200 N·m·s/rad at rest, a linearization valid only below 2 mrad/s; the
   integrators reject them as a disturbance. The accelerometer output keeps its lever arm, so
   the model knows that it reads the frame's angular acceleration (θ_acc ≈ θ + (r₃/g) θ̈).
2. **Rate loop**: PI on the gyro, commanding the motor voltage at 1 kHz (ZOH plus one step of
   computation: a delay of 1.5 ms, Padé). Gains for the crossover ``rate_crossover_hz`` and
   the PI zero a fifth of it.
3. **Position loop**: PI on the accelerometer angle through the 50 Hz integrate-and-dump converter
   (average and hold: ``sinc²``, a delay of 20 ms), around the closed rate loop. Gains for the
   crossover ``crossover_hz`` and the phase margin ``phase_margin_deg``: the PI zero takes the
   phase the plant leaves above the target, the gain puts the crossover where asked.
4. **Filtered arms** (:func:`arm_designs`): a filter in the position loop adds its lag. The
   steady-state Kalman filter of the identified model (:func:`steady_filter`, a discrete system at
   50 Hz) goes in series with the converter, and the position loop gets the same phase margin at
   the highest crossover, up to the asked one, that leaves the PI at least the phase of a zero at
   a fifth of the crossover (the rate loop's rule; :data:`MIN_PI_LAG_DEG`). Sage–Husa and ours run
   on the same model, so they share that design.
5. **Report** crossover, gain and phase margins of every loop, the raw design's margins with the
   filter's lag added (what a loop designed for the raw converter alone would keep), Bode and step
   plots.
"""

from __future__ import annotations

import argparse
import functools
import json
import logging
import math
import shutil
import sys
import tempfile
from dataclasses import asdict, dataclass
from pathlib import Path

import control
import numpy as np

from experiments.errors import StudyError

__all__ = ["PITCH_AXIS", "Targets", "Design", "linearize", "design", "designed", "controller_gains", "main",
           "DESIGN_PARAMETERS", "steady_filter", "arm_designs", "arm_gains", "MIN_PI_LAG_DEG", "FILTERED_ARMS"]

log = logging.getLogger(__name__)

PITCH_AXIS = Path(__file__).resolve().parents[1] / "fmus" / "build" / "PitchAxis.fmu"
#: FMU parameters of the design model (and of the small-amplitude check against it).
DESIGN_PARAMETERS = {"bearing.tau_c": 0.0, "bearing.tau_s": 0.0}
_STATES = ("i_m", "frame.theta", "w")
_OUTPUTS = ("w_gyro", "theta_acc", "theta")
#: Control step (the controller's slave step) and the converter period, s.
CONTROL_STEP, ADC_PERIOD = 1e-3, 0.02
#: Frequencies of the loop analysis, rad/s (up to the converter's Nyquist frequency).
_W = np.logspace(-4, math.log10(math.pi / ADC_PERIOD), 3000)
#: Least phase lag left to the position PI: its zero at a fifth of the crossover, as the rate loop's.
MIN_PI_LAG_DEG = math.degrees(math.atan(1.0 / 5.0))
#: The arms whose position loop closes through a filter of the identified model (they share its design).
FILTERED_ARMS = ("sage_husa", "adaptive")


@dataclass(frozen=True)
class Targets:
    """What the design is asked for.

    Attributes
    ----------
    crossover_hz : float
        Position-loop crossover frequency, Hz.
    phase_margin_deg : float
        Position-loop phase margin, degrees.
    rate_crossover_hz : float
        Rate-loop crossover frequency, Hz.
    rate_limit : float
        Largest rate command, rad/s (a saturation, not part of the linear design).
    """

    crossover_hz: float = 0.4
    phase_margin_deg: float = 60.0
    rate_crossover_hz: float = 2.0
    rate_limit: float = 0.3


@dataclass
class Design:
    """The gains and what the linear analysis says about them (SI units; margins in dB and degrees)."""

    kp_rate: float
    ki_rate: float
    kp_pos: float
    ki_pos: float
    rate_limit: float
    rate_crossover_hz: float
    rate_phase_margin_deg: float
    rate_gain_margin_db: float
    crossover_hz: float
    phase_margin_deg: float
    gain_margin_db: float
    settling_time_s: float
    targets: dict
    filtered: bool = False

    def gains(self) -> dict:
        """Parameters of :class:`cosim.blocks.nested.NestedLoopController`."""
        return {"kp_pos": self.kp_pos, "ki_pos": self.ki_pos, "kp_rate": self.kp_rate, "ki_rate": self.ki_rate,
                "rate_limit": self.rate_limit}


def linearize(fmu: Path = PITCH_AXIS, *, parameters: dict | None = None, states=_STATES, inputs=("u",),
              outputs=_OUTPUTS) -> control.StateSpace:
    """An FMU linearized about its initial state from its directional derivatives (PitchAxis about level by default).

    Parameters
    ----------
    fmu : Path
        The FMU (Model Exchange interface, ``providesDirectionalDerivative``).
    parameters : dict, optional
        FMU parameters; default :data:`DESIGN_PARAMETERS`.
    states, inputs, outputs : sequence of str
        The states kept (the others are not reachable from ``inputs``, e.g. the accelerometer's
        bias random walk), the inputs and the outputs, by name.

    Returns
    -------
    control.StateSpace
        By default states ``i_m, frame.theta, w``; input ``u`` [V]; outputs ``w_gyro``
        [rad/s], ``theta_acc``, ``theta`` [rad].
    """
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Model

    fmu = Path(fmu)
    if not fmu.is_file():
        raise StudyError(f"{fmu} not found: run `make fmus`")
    md = read_model_description(str(fmu))
    refs = {v.name: v.valueReference for v in md.modelVariables}
    derivs = {d.variable.derivative.name: d.variable.valueReference for d in md.derivatives}
    unknown = sorted({*states, *inputs, *outputs} - set(refs))
    if unknown or set(states) - set(derivs):
        raise StudyError(f"{fmu.name}: no variable or state {', '.join(unknown or sorted(set(states) - set(derivs)))}")
    unzipdir = tempfile.mkdtemp(prefix="linearize_")
    try:
        extract(str(fmu), unzipdir)
        model = FMU2Model(guid=md.guid, unzipDirectory=unzipdir, modelIdentifier=md.modelExchange.modelIdentifier,
                          instanceName="linearize")
        model.instantiate()
        model.setupExperiment(startTime=0.0)
        for name, value in (DESIGN_PARAMETERS if parameters is None else parameters).items():
            model.setReal([refs[name]], [float(value)])
        model.enterInitializationMode()
        model.exitInitializationMode()
        model.enterContinuousTimeMode()
        x_refs = [refs[s] for s in states]
        dx_refs = [derivs[s] for s in states]
        u_refs = [refs[u] for u in inputs]
        y_refs = [refs[o] for o in outputs]

        def jac(unknown, known):
            cols = [model.getDirectionalDerivative(unknown, known, list(np.eye(len(known))[j]))
                    for j in range(len(known))]
            return np.array(cols, dtype=float).T

        A, B = jac(dx_refs, x_refs), jac(dx_refs, u_refs)
        C, D = jac(y_refs, x_refs), jac(y_refs, u_refs)
        model.terminate()
        model.freeInstance()
    finally:
        shutil.rmtree(unzipdir, ignore_errors=True)
    return control.ss(A, B, C, D, inputs=list(inputs), outputs=list(outputs), states=list(states))


def _delay(seconds: float, order: int = 3) -> control.TransferFunction:
    num, den = control.pade(seconds, order)
    return control.tf(num, den)


def converter_response(w: np.ndarray, period: float = ADC_PERIOD) -> np.ndarray:
    """Integrate-and-dump over ``period`` then hold: :math:`((1 - e^{-sT})/(sT))^2` at :math:`s = j\\omega`."""
    s = 1j * w * period
    return ((1.0 - np.exp(-s)) / s) ** 2


def steady_filter(model) -> control.StateSpace:
    """The steady-state Kalman filter of ``model`` as a discrete system, measurement → estimate.

    Parameters
    ----------
    model : estimator state space
        ``A``, ``C``, ``Q``, ``R`` and ``dt`` of the filter model (:func:`experiments.cases.filter_model`).

    Returns
    -------
    control.StateSpace
        Sample time ``model.dt``: :math:`\\hat x_k = F \\hat x_{k-1} + K z_k`, :math:`F = (I - KC)A`,
        output :math:`C \\hat x_k = CF \\hat x_{k-1} + CK z_k`.
    """
    import scipy.linalg

    A, C, Q, R = model.A, model.C.reshape(1, -1), model.Q, float(model.R)
    P = scipy.linalg.solve_discrete_are(A.T, C.T, Q, np.array([[R]]))
    K = P @ C.T / (C @ P @ C.T + R).item()
    F = (np.eye(A.shape[0]) - K @ C) @ A
    return control.ss(F, K, C @ F, C @ K, model.dt)


def filter_response(model, w: np.ndarray) -> np.ndarray:
    """Frequency response of :func:`steady_filter` at ``w`` rad/s."""
    import warnings

    f = steady_filter(model)
    with warnings.catch_warnings():  # the grid ends at the Nyquist frequency, which rounding may pass
        warnings.filterwarnings("ignore", "__call__: evaluation above Nyquist frequency")
        return np.atleast_1d(np.squeeze(f(np.exp(1j * np.asarray(w) * f.dt))))


def _pi(kp: float, wi: float) -> control.TransferFunction:
    return control.tf([kp, kp * wi], [1.0, 0.0])


def _margins(L: np.ndarray, w: np.ndarray) -> tuple[float, float, float]:
    """(gain crossover Hz, phase margin deg, gain margin dB) of a loop's frequency response on ``w``."""
    gm, pm, _, _, wgc, _ = control.stability_margins(control.frd(L, w))
    gm_db = 20.0 * math.log10(gm) if np.isfinite(gm) and gm > 0 else math.inf
    return wgc / (2.0 * math.pi), pm, gm_db


def rate_loop(plant: control.StateSpace, kp_rate: float, ki_rate: float):
    """The rate loop's open-loop system, and the closed rate loop from rate command to (theta_acc, theta)."""
    c_rate = _pi(kp_rate, ki_rate / kp_rate) * _delay(1.5 * CONTROL_STEP, 2)
    p_w = control.tf(plant[0, 0])
    voltage = control.feedback(c_rate, p_w)  # rate command -> motor voltage
    return c_rate * p_w, control.tf(plant[1, 0]) * voltage, control.tf(plant[2, 0]) * voltage


def _position_gains(g: complex, w: float, phase_margin_deg: float) -> tuple[float, float]:
    """PI gains (kp, ki) that put the crossover of ``PI · G`` at ``w`` with the asked phase margin, ``g = G(jw)``."""
    spare = 180.0 + math.degrees(np.angle(g)) - phase_margin_deg
    if not 0.0 <= spare < 90.0:
        raise StudyError(f"phase margin {phase_margin_deg}° at {w / (2 * math.pi):.3g} Hz is out of reach: the plant "
                         f"leaves {180.0 + math.degrees(np.angle(g)):.1f}° there; ask for a lower crossover or margin")
    wi = w * math.tan(math.radians(spare))
    kp = 1.0 / (abs(g) * abs(1.0 + wi / (1j * w)))
    return kp, kp * wi


def position_loop(design: Design, to_acc, w: np.ndarray = _W, extra: np.ndarray | None = None) -> np.ndarray:
    """Open position loop PI · (rate command → theta_acc) · converter (· ``extra``) on ``w``."""
    L = _pi(design.kp_pos, design.ki_pos / design.kp_pos)(1j * w) * to_acc(1j * w) * converter_response(w)
    return L if extra is None else L * extra


def closed_position_loop(design: Design, to_acc, to_theta, sensor: control.StateSpace | None = None):
    """Reference → true attitude, for the step response.

    Without ``sensor`` continuous, the converter as a 20 ms delay (Padé). With a discrete ``sensor``
    (:func:`steady_filter`) in the feedback, sampled at its rate: the loop is then hundreds of times
    slower than the closed rate loop, which is taken as ideal (rate command → θ an integrator), and
    the converter as one sample of delay; the PI by Tustin.
    """
    c_pos = _pi(design.kp_pos, design.ki_pos / design.kp_pos)
    if sensor is None:
        return control.minreal(c_pos * to_theta / (1 + c_pos * to_acc * _delay(ADC_PERIOD, 3)), verbose=False)
    dt = sensor.dt
    forward = control.c2d(c_pos, dt, "tustin") * control.tf([dt], [1.0, -1.0], dt)
    return control.feedback(forward, control.tf([1.0], [1.0, 0.0], dt) * control.tf(sensor))


def _highest_crossover(g: np.ndarray, w: np.ndarray, w_max: float, needed_deg: float) -> float:
    """The highest frequency up to ``w_max`` at which the phase of ``g`` (on ``w``) stays above −180° + ``needed_deg``
    from low frequency on (linear interpolation between grid points)."""
    leaves = 180.0 + np.degrees(np.unwrap(np.angle(g)))
    ok = leaves >= needed_deg
    if not ok[0]:
        raise StudyError(f"the position loop leaves less than {needed_deg:.1f}° at {w[0] / (2 * math.pi):.2g} Hz")
    k = int(np.argmin(ok)) if not ok.all() else w.size - 1  # first grid point that fails
    if ok.all() or w[k - 1] >= w_max:
        return w_max
    w_k = float(np.interp(needed_deg, [leaves[k], leaves[k - 1]], [w[k], w[k - 1]]))
    return min(w_k, w_max)


def design(targets: Targets = Targets(), *, plant: control.StateSpace | None = None,
           filter_model=None) -> tuple[Design, dict]:
    """Choose the gains for ``targets`` on the linearized plant; return them and the systems for plotting.

    Parameters
    ----------
    targets : Targets
    plant : control.StateSpace, optional
        From :func:`linearize` (linearized when not given).
    filter_model : optional
        A filter model (:func:`experiments.cases.filter_model`): its steady Kalman filter
        (:func:`steady_filter`) goes in the position loop, whose crossover is then the highest up to
        ``targets.crossover_hz`` at which the phase margin is reached (:data:`MIN_PI_LAG_DEG`).

    Returns
    -------
    Design, dict
        The design, and ``plant``, ``l_rate``, ``to_acc``, ``to_theta``, ``closed`` (reference → θ),
        ``w_rate`` and, with a filter, ``sensor`` (the steady filter).
    """
    plant = linearize() if plant is None else plant
    # rate loop: PI zero a fifth of the crossover; gain for |L| = 1 there
    wr = 2 * math.pi * targets.rate_crossover_hz
    c_unit = _pi(1.0, wr / 5.0) * _delay(1.5 * CONTROL_STEP, 2) * control.tf(plant[0, 0])
    kp_rate = 1.0 / abs(c_unit(1j * wr))
    ki_rate = kp_rate * wr / 5.0
    l_rate, to_acc, to_theta = rate_loop(plant, kp_rate, ki_rate)
    w_rate = np.logspace(-1, math.log10(math.pi / CONTROL_STEP), 2000)
    fr, pmr, gmr = _margins(l_rate(1j * w_rate), w_rate)
    # position loop through the converter (and the filter's steady lag)
    sensor = None if filter_model is None else steady_filter(filter_model)
    extra = None if sensor is None else filter_response(filter_model, _W)

    def g(w):
        resp = to_acc(1j * w) * converter_response(w)
        return resp if sensor is None else resp * filter_response(filter_model, w)

    wp = 2 * math.pi * targets.crossover_hz
    if sensor is not None:
        wp = _highest_crossover(g(_W), _W, wp, targets.phase_margin_deg + MIN_PI_LAG_DEG)
    kp_pos, ki_pos = _position_gains(g(np.array([wp]))[0], wp, targets.phase_margin_deg)
    d = Design(kp_rate, ki_rate, kp_pos, ki_pos, targets.rate_limit, fr, pmr, gmr, math.nan, math.nan, math.nan,
               math.nan, asdict(targets), sensor is not None)
    d.crossover_hz, d.phase_margin_deg, d.gain_margin_db = _margins(position_loop(d, to_acc, extra=extra), _W)
    closed = closed_position_loop(d, to_acc, to_theta, sensor)
    t_end = None if sensor is None else 40.0 / (2 * math.pi * d.crossover_hz)
    d.settling_time_s = float(control.step_info(closed, T=None if t_end is None else np.arange(0.0, t_end, sensor.dt),
                                                SettlingTimeThreshold=0.02)["SettlingTime"])
    systems = {"plant": plant, "l_rate": l_rate, "to_acc": to_acc, "to_theta": to_theta, "closed": closed,
               "w_rate": w_rate}
    if sensor is not None:
        systems["sensor"] = sensor
    return d, systems


@functools.lru_cache(maxsize=4)
def designed(targets: Targets = Targets()) -> Design:
    """The design for ``targets`` on the PitchAxis FMU, computed once per process (what the bench scenario uses)."""
    return design(targets)[0]


def controller_gains(targets: Targets = Targets()) -> dict:
    """The controller parameters of :func:`designed`, as plain floats."""
    return {k: float(v) for k, v in designed(targets).gains().items()}


@functools.lru_cache(maxsize=8)
def _filtered_design(model_json: str, targets: Targets) -> Design:
    from estimator.identify import ArimaModel
    from experiments.cases import filter_model

    return design(targets, filter_model=filter_model(ArimaModel.from_dict(json.loads(model_json))))[0]


def arm_designs(model: dict, targets: Targets = Targets()) -> dict[str, Design]:
    """The design of each arm: ``raw`` through the converter; the filtered arms (:data:`FILTERED_ARMS`) with the
    steady Kalman filter of ``model`` (an :meth:`ArimaModel.to_dict`) in series, one design they share.
    Computed once per process and model."""
    shared = _filtered_design(json.dumps(model, sort_keys=True), targets)
    return {"raw": designed(targets), **{arm: shared for arm in FILTERED_ARMS}}


def arm_gains(arm: str, model: dict | None, targets: Targets = Targets()) -> dict:
    """The controller parameters of ``arm`` (:func:`arm_designs`; ``model`` unused for ``raw``), as plain floats."""
    if arm == "raw":
        return controller_gains(targets)
    return {k: float(v) for k, v in arm_designs(model, targets)[arm].gains().items()}


def filter_margins(d: Design, systems: dict, models: dict) -> dict:
    """Position-loop margins with each filter's steady-state lag added (``models``: name → StateSpace)."""
    out = {}
    for name, model in models.items():
        f, pm, gm = _margins(position_loop(d, systems["to_acc"], extra=filter_response(model, _W)), _W)
        out[name] = {"crossover_hz": f, "phase_margin_deg": pm, "gain_margin_db": gm}
    return out


def plot(out: Path, d: Design, systems: dict, filters: dict | None = None) -> list[Path]:
    """Bode plots of both loops and the position step response; returns the PNG paths."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    paths = []
    fig, axes = plt.subplots(2, 2, figsize=(12, 7), sharex="col")
    for col, (title, w, L, margins) in enumerate((
            ("rate loop", systems["w_rate"], systems["l_rate"](1j * systems["w_rate"]),
             (d.rate_crossover_hz, d.rate_phase_margin_deg, d.rate_gain_margin_db)),
            ("position loop (through the 50 Hz converter)", _W, position_loop(d, systems["to_acc"]),
             (d.crossover_hz, d.phase_margin_deg, d.gain_margin_db)))):
        f = w / (2 * math.pi)
        axes[0, col].semilogx(f, 20 * np.log10(np.abs(L)), label="designed loop")
        axes[1, col].semilogx(f, np.degrees(np.unwrap(np.angle(L))), label="designed loop")
        if col == 1:
            for name, extra in (filters or {}).items():
                Lf = L * extra
                axes[0, col].semilogx(f, 20 * np.log10(np.abs(Lf)), lw=0.8, label=f"with {name}'s steady lag")
                axes[1, col].semilogx(f, np.degrees(np.unwrap(np.angle(Lf))), lw=0.8, label=f"with {name}'s steady lag")
        axes[0, col].axhline(0, color="k", lw=0.6)
        axes[1, col].axhline(-180, color="k", lw=0.6)
        axes[0, col].set_title(f"{title}: crossover {margins[0]:.3g} Hz, PM {margins[1]:.1f}°, GM {margins[2]:.1f} dB")
        axes[0, col].set_ylabel("|L| [dB]")
        axes[1, col].set_ylabel("arg L [deg]")
        axes[1, col].set_xlabel("frequency [Hz]")
        for ax in axes[:, col]:
            ax.grid(True, which="both")
            ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(out / "design_bode.png", dpi=110)
    plt.close(fig)
    paths.append(out / "design_bode.png")
    t = np.linspace(0, max(5.0, 3 * d.settling_time_s), 2000)
    resp = control.step_response(systems["closed"], t)
    fig, ax = plt.subplots(figsize=(8, 3.5))
    ax.plot(resp.time, np.squeeze(resp.outputs), label="reference → true attitude θ (linear)")
    ax.axvline(d.settling_time_s, color="k", ls=":", label=f"2 % settling {d.settling_time_s:.2f} s")
    ax.set(xlabel="time [s]", ylabel="θ / reference", title="Position loop, unit step (linear, converter as Padé delay)")
    ax.grid(True)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out / "design_step.png", dpi=110)
    plt.close(fig)
    paths.append(out / "design_step.png")
    return paths


def _model_file(path: Path) -> dict:
    """The filter model (:meth:`ArimaModel.to_dict`) in ``path``: a paper study's ``summary.json`` or the model itself."""
    data = json.loads(Path(path).read_text())
    return data["model"] if "model" in data else data


def main(argv: list[str] | None = None) -> int:
    """Command line: ``python -m experiments.design --out DIR [--crossover-hz F] [--phase-margin DEG] [--rate-crossover-hz F]
    [--model FILE]`` (FILE: a paper study's ``summary.json`` or a model JSON; adds the filtered arms' design)."""
    parser = argparse.ArgumentParser(prog="python -m experiments.design", description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, required=True)
    parser.add_argument("--crossover-hz", type=float, default=Targets.crossover_hz)
    parser.add_argument("--phase-margin", type=float, default=Targets.phase_margin_deg)
    parser.add_argument("--rate-crossover-hz", type=float, default=Targets.rate_crossover_hz)
    parser.add_argument("--model", type=Path, default=None,
                        help="filter model (a paper study's summary.json): also design the filtered arms")
    args = parser.parse_args(argv)
    targets = Targets(args.crossover_hz, args.phase_margin, args.rate_crossover_hz)
    try:
        d, systems = design(targets)
        model = None if args.model is None else _model_file(args.model)
        arms = {"raw": d} if model is None else arm_designs(model, targets)
    except (StudyError, OSError, KeyError, ValueError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    args.out.mkdir(parents=True, exist_ok=True)
    lag = None
    if model is not None:
        from experiments.cases import filter_model

        lag = {"the identified model": filter_response(filter_model(model), _W)}
    plot(args.out, d, systems, lag)
    (args.out / "design.json").write_text(json.dumps({**asdict(d), "arms": {a: asdict(x) for a, x in arms.items()}},
                                                     indent=2, default=float))
    print(f"rate loop: crossover {d.rate_crossover_hz:.3g} Hz, PM {d.rate_phase_margin_deg:.1f}°, GM {d.rate_gain_margin_db:.1f} dB")
    for arm, a in arms.items():
        shared = [b for b in arms if b != arm and arms[b] is a]
        print(f"position loop, {arm}{' (converter + steady filter)' if a.filtered else ''}"
              f"{f', shared with {shared[0]}' if shared else ''}: crossover {a.crossover_hz:.3g} Hz, "
              f"PM {a.phase_margin_deg:.1f}°, GM {a.gain_margin_db:.1f} dB, 2 % settling {a.settling_time_s:.3g} s, "
              f"gains {json.dumps({k: round(float(v), 6) for k, v in a.gains().items()})}")
    if model is None:
        print("(the filtered arms' design needs the filter model: --model OUT/summary.json)")
    print(f"wrote {args.out / 'design.json'}, design_bode.png, design_step.png")
    return 0


if __name__ == "__main__":
    sys.exit(main())
