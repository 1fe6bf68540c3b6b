"""A discrete PID controller block with output limits, anti-windup and an on/off mode."""

from __future__ import annotations

import math
from pathlib import Path

from cosim.block import CStep, PythonBlock

__all__ = ["PID"]


class PID(PythonBlock):
    r"""Sampled PID controller (backward Euler), the zero-order-hold output of a DAC.

    At each step of length :math:`h`, with :math:`e_k = r_k - y_k`:

    .. math::

        I_k &= I_{k-1} + k_i\, e_k\, h \quad\text{(frozen while the output saturates outward)}\\
        D_k &= -k_d\, \dot y_k \quad\text{with}\quad \dot y_k = \begin{cases}
              \text{input ``rate``} & \text{if ``use_rate_input``}\\
              (y_k - y_{k-1})/h & \text{otherwise}\end{cases}\\
        u_k &= \operatorname{clip}(k_p e_k + I_k + D_k,\ u_{min},\ u_{max})

    The derivative acts on the measurement (no derivative kick on setpoint steps); with a
    gyro the measured rate is the better derivative. ``mode = "off"`` holds ``u = 0`` and
    resets the integral; any other mode (e.g. ``"levelling"``) controls. Direct feedthrough:
    the output reacts to this step's measurement, so the master steps it after the plant.

    Parameters
    ----------
    kp, ki, kd : float
        Gains (output units per input unit, per second, times seconds).
    u_min, u_max : float
        Output limits.
    setpoint : float
        Used when the ``setpoint`` input is not connected (``use_setpoint_input`` False).
    sign : float
        ``+1`` or ``-1``: multiply the output (plants with negative gain).
    """

    inputs = {"measurement": 0.0, "setpoint": 0.0, "rate": 0.0}
    outputs = {"u": 0.0, "error": 0.0}
    parameters = {"kp": 1.0, "ki": 0.0, "kd": 0.0, "u_min": -math.inf, "u_max": math.inf, "setpoint": 0.0,
                  "use_setpoint_input": False, "use_rate_input": False, "sign": 1.0, "mode": "on"}
    direct_feedthrough = True
    c_step = CStep(Path(__file__).with_name("pid.c"), "pid_step")

    def initialize(self, t0: float) -> None:
        self._integral = 0.0
        self._y_prev: float | None = None

    def step(self, t: float, dt: float) -> None:
        p = self.p
        y = self["measurement"]
        r = self["setpoint"] if p["use_setpoint_input"] else p["setpoint"]
        e = r - y
        self["error"] = e
        if p["mode"] == "off":
            self._integral, self._y_prev = 0.0, y
            self["u"] = 0.0
            return
        if p["use_rate_input"]:
            dy = self["rate"]
        else:
            dy = 0.0 if self._y_prev is None else (y - self._y_prev) / dt
        self._y_prev = y
        integral = self._integral + p["ki"] * e * dt
        u = p["kp"] * e + integral - p["kd"] * dy
        lo, hi = p["u_min"], p["u_max"]
        if u > hi:
            u = hi
            if p["ki"] * e < 0:
                self._integral = integral
        elif u < lo:
            u = lo
            if p["ki"] * e > 0:
                self._integral = integral
        else:
            self._integral = integral
        self["u"] = p["sign"] * u

    def c_parameters(self) -> list[float] | None:
        """``kp, ki, kd, u_min, u_max, setpoint, use_setpoint_input, use_rate_input, sign, off`` for pid.c."""
        p = self.p
        try:
            gains = [float(p[k]) for k in ("kp", "ki", "kd", "u_min", "u_max", "setpoint")]
            sign = float(p["sign"])
        except (TypeError, ValueError):  # step() reports such a parameter in Python
            return None
        flags = [float(bool(p["use_setpoint_input"])), float(bool(p["use_rate_input"]))]
        return [*gains, *flags, sign, float(p["mode"] == "off")]

    def c_state(self) -> list[float]:
        """``integral, y_prev, has_y_prev``."""
        has = self._y_prev is not None
        return [self._integral, self._y_prev if has else 0.0, float(has)]
