"""The stabilized platform's nested-loop controller: position loop, rate loop, motor voltage."""

from __future__ import annotations

import math
from typing import Any, ClassVar

from cosim.block import PythonBlock

__all__ = ["NestedLoopController", "MODES"]

#: Operating modes: the attitude that closes the position loop, or none.
MODES = ("pos", "levelling", "manual", "off")


class NestedLoopController(PythonBlock):
    r"""Position loop on an attitude reference around a rate loop on the gyro, commanding the motor voltage.

    At each control step :math:`h` (the slave's step), with the attitude :math:`y` chosen by the mode:

    .. math::

        e_k = r_k - y_k, \qquad
        \omega^*_k = \operatorname{clip}\!\left(k_{p,\theta} e_k + I_{\theta,k},\ \pm\omega_{\max}\right)

        \epsilon_k = \omega^*_k - \omega_{g,k}, \qquad
        u_k = \operatorname{clip}\!\left(k_{p,\omega} \epsilon_k + I_{\omega,k},\ u_{\min}, u_{\max}\right)

    with :math:`I_{\theta,k} = I_{\theta,k-1} + k_{i,\theta} e_k h` and
    :math:`I_{\omega,k} = I_{\omega,k-1} + k_{i,\omega} \epsilon_k h`. **Anti-windup**: an
    integrator is frozen while its loop's output saturates in the direction it would push.

    **Modes** (parameter ``mode``, tunable, so a scenario event can switch it): ``"pos"`` — the
    POS attitude (input ``pos``) closes the position loop (normal operation); ``"levelling"`` —
    the accelerometer attitude, raw or filtered (input ``levelling``); ``"manual"`` — the
    operator's rate command (input ``manual_rate``) drives the rate loop directly; ``"off"`` —
    :math:`u = 0`, integrators reset.

    **Bumpless switch**: when the mode changes into a position mode, the position integrator is
    set so that the rate command equals the last one,
    :math:`I_\theta \leftarrow \omega^*_{k-1} - k_{p,\theta} e_k`; the difference between the
    two attitude sources then decays through the loop instead of stepping the motor (Åström &
    Hägglund, *Advanced PID Control*, 2006, §3.5). ``bumpless = false`` disables it (for comparison).

    Parameters
    ----------
    kp_pos : float
        Position-loop gain, (rad/s)/rad.
    ki_pos : float
        Position-loop integral gain, (rad/s)/(rad s).
    kp_rate : float
        Rate-loop gain, V/(rad/s).
    ki_rate : float
        Rate-loop integral gain, V/rad.
    rate_limit : float
        Largest rate command, rad/s.
    u_min, u_max : float
        Motor voltage limits, V.
    reference : float
        Attitude reference, rad (0: level).
    mode : {"pos", "levelling", "manual", "off"}
    bumpless : bool
    """

    inputs: ClassVar[dict[str, float]] = {"pos": 0.0, "levelling": 0.0, "rate": 0.0, "manual_rate": 0.0}
    outputs: ClassVar[dict[str, float]] = {"u": 0.0, "rate_command": 0.0, "measurement": 0.0, "error": 0.0}
    parameters: ClassVar[dict[str, Any]] = {"kp_pos": 5.0, "ki_pos": 1.0, "kp_rate": 100.0, "ki_rate": 1000.0,
                                            "rate_limit": 0.5, "u_min": -24.0, "u_max": 24.0, "reference": 0.0,
                                            "mode": "levelling", "bumpless": True}
    direct_feedthrough: ClassVar[bool] = True

    def initialize(self, t0: float) -> None:
        if self.p["mode"] not in MODES:
            raise ValueError(f"NestedLoopController: mode must be one of {', '.join(MODES)}, got {self.p['mode']!r}")
        if not (self.p["rate_limit"] > 0 and self.p["u_max"] > self.p["u_min"]):
            raise ValueError("NestedLoopController: rate_limit must be positive and u_max > u_min")
        self._i_pos = self._i_rate = 0.0
        self._mode = self.p["mode"]
        self._rate_command = 0.0

    def _attitude(self, mode: str) -> float:
        return self["pos"] if mode == "pos" else self["levelling"]

    def _switch(self, mode: str) -> None:
        """Enter ``mode``; into a position mode, keep the rate command where it was (bumpless)."""
        if mode not in MODES:
            raise ValueError(f"NestedLoopController: mode must be one of {', '.join(MODES)}, got {mode!r}")
        if mode == "off":
            self._i_pos = self._i_rate = 0.0
        elif mode != "manual" and self.p["bumpless"]:
            e = self.p["reference"] - self._attitude(mode)
            self._i_pos = self._rate_command - self.p["kp_pos"] * e
        self._mode = mode

    @staticmethod
    def _limit(value: float, integral: float, increment: float, lo: float, hi: float) -> tuple[float, float]:
        """Clip ``value + increment`` to [lo, hi]; the integral takes the increment unless that pushes outward."""
        out = value + increment
        if out > hi:
            return hi, integral + increment if increment < 0 else integral
        if out < lo:
            return lo, integral + increment if increment > 0 else integral
        return out, integral + increment

    def step(self, t: float, dt: float) -> None:
        p = self.p
        if p["mode"] != self._mode:
            self._switch(p["mode"])
        mode = self._mode
        if mode == "off":
            self.values.update(u=0.0, rate_command=0.0, error=0.0, measurement=self["levelling"])
            self._rate_command = 0.0
            return
        if mode == "manual":
            w_cmd = max(-p["rate_limit"], min(p["rate_limit"], self["manual_rate"]))
            e, y = 0.0, self["levelling"]
        else:
            y = self._attitude(mode)
            e = p["reference"] - y
            w_cmd, self._i_pos = self._limit(p["kp_pos"] * e + self._i_pos, self._i_pos, p["ki_pos"] * e * dt,
                                             -p["rate_limit"], p["rate_limit"])
        eps = w_cmd - self["rate"]
        u, self._i_rate = self._limit(p["kp_rate"] * eps + self._i_rate, self._i_rate, p["ki_rate"] * eps * dt,
                                      p["u_min"], p["u_max"])
        self._rate_command = w_cmd
        self.values.update(u=u, rate_command=w_cmd, measurement=y, error=e)
        if not math.isfinite(u):
            raise ValueError(f"NestedLoopController: non-finite command at t = {t:g} s (inputs {self.values})")
