"""Small co-simulation blocks used by the studies."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any, ClassVar

from cosim.block import CStep, PythonBlock

__all__ = ["AveragingADC", "LevellingAngles"]

#: Relative slack when deciding whether a sample instant has been reached (as estimator.blocks).
_TIME_SLACK = 1e-9


class AveragingADC(PythonBlock):
    r"""An integrate-and-dump converter: the mean of the input over each ``period``, held for the next.

    .. math:: y(t) = \frac{1}{m}\sum_{i=1}^{m} u(t_{j-1} + i h), \qquad t_j \le t < t_{j+1},\ t_j = t_0 + jT

    where :math:`h` is the master step and :math:`m = T/h`. Its boxcar response
    :math:`|\mathrm{sinc}(fT)|` is the anti-aliasing of the 50 Hz read-out: at the propeller's blade
    passage frequency and its harmonics (95, 190, 285 Hz with T = 20 ms) it attenuates by 26–27 dB,
    where a bare sample of the 1 kHz signal would alias them at full amplitude to 5, 10 and 15 Hz.
    It publishes at the same instants as the estimator's filter blocks sample (the end of the step
    that reaches a multiple of ``period`` since ``initialize``), so a filter behind it reads each
    conversion as soon as it is made. Before the first conversion it outputs 0.

    Parameters
    ----------
    period : float
        Conversion period in seconds, > 0.
    """

    inputs: ClassVar[dict[str, float]] = {"u": 0.0}
    outputs: ClassVar[dict[str, float]] = {"y": 0.0}
    parameters: ClassVar[dict[str, Any]] = {"period": 0.02}
    direct_feedthrough: ClassVar[bool] = True
    c_step: ClassVar[CStep] = CStep(Path(__file__).with_name("averaging_adc.c"), "averaging_adc_step")

    def initialize(self, t0: float) -> None:
        if not self.p["period"] > 0:
            raise ValueError(f"AveragingADC: period must be positive, got {self.p['period']}")
        self._t0 = float(t0)
        self._samples = 0
        self._sum, self._count = 0.0, 0
        self["y"] = 0.0

    def step(self, t: float, dt: float) -> None:
        self._sum += self["u"]
        self._count += 1
        due = math.floor((t + dt - self._t0) / self.p["period"] + _TIME_SLACK) - self._samples
        if due > 0:
            self["y"] = self._sum / self._count
            self._sum, self._count = 0.0, 0
            self._samples += due

    def c_parameters(self) -> list[float] | None:
        """``period, time slack`` for averaging_adc.c."""
        try:
            return [float(self.p["period"]), _TIME_SLACK]
        except (TypeError, ValueError):  # initialize() reports it
            return None

    def c_state(self) -> list[float]:
        """``t0, samples, sum, count``."""
        return [self._t0, float(self._samples), self._sum, float(self._count)]


class LevellingAngles(PythonBlock):
    r"""Roll and pitch of the frame from a three-axis accelerometer (frame axes, z down).

    Still and level the specific force is :math:`f = (0, 0, -g)`; tilted, :math:`f = -g\,d` with
    :math:`d` the local-down direction in frame axes, so

    .. math:: \phi = \operatorname{atan2}(-f_2, -f_3), \qquad
              \theta = \operatorname{atan2}\!\left(f_1, \sqrt{f_2^2 + f_3^2}\right)

    (the ThreeAxisPlatform's ``roll`` and ``pitch`` of the down vector, as the accelerometer sees
    it). Outputs in radians.
    """

    inputs: ClassVar[dict[str, float]] = {"f1": 0.0, "f2": 0.0, "f3": -9.80665}
    outputs: ClassVar[dict[str, float]] = {"roll": 0.0, "pitch": 0.0}
    parameters: ClassVar[dict[str, Any]] = {}
    direct_feedthrough: ClassVar[bool] = True

    def step(self, t: float, dt: float) -> None:
        f1, f2, f3 = self["f1"], self["f2"], self["f3"]
        self["roll"] = math.atan2(-f2, -f3)
        self["pitch"] = math.atan2(f1, math.hypot(f2, f3))
