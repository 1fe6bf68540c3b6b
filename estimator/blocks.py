r"""The filters as co-simulation blocks (:class:`cosim.block.PythonBlock`).

Each block has one input, the measurement ``z``, and outputs the filtered measurement, its
variance, the innovation, the measurement noise variance in use ``r_hat`` and the forgetting
factor ``b_k`` (NaN for the standard filter), so studies can plot the adaptation; the adaptive
block also outputs the fading factor ``lambda`` (:math:`\lambda_k \ge 1`). The output is
``b_k``, not ``b``, because ``b`` is the parameter (the nominal forgetting factor), and a
block's variable names must be unique for recording by pattern (``"sensor.*"``). Its parameters
are ``model`` (a :class:`~estimator.statespace.StateSpace`, e.g. ``ArimaModel.state_space()``)
and the keyword options of the filter class.

Sampling: the model is discrete-time. With ``model.dt`` set, the block filters one sample
whenever a multiple of ``dt`` since ``initialize(t0)`` is reached and holds its outputs in
between, so it can run inside a faster co-simulation; a step longer than ``dt`` would skip
samples and raises :class:`~estimator.errors.ModelError`. Without ``dt`` every step is a sample.
"""

from __future__ import annotations

import inspect
import math
from typing import Any, ClassVar

from cosim.block import PythonBlock

from estimator.adaptive import AdaptiveKalmanFilter, SageHusaFilter
from estimator.errors import ModelError
from estimator.kalman import KalmanFilter
from estimator.statespace import StateSpace

__all__ = ["KalmanFilterBlock", "SageHusaBlock", "AdaptiveKalmanBlock"]

#: Relative slack when deciding whether a sample instant has been reached (float time).
_TIME_SLACK = 1e-9


def _options(cls) -> dict[str, Any]:
    """The filter constructor's keyword-only options and their defaults (``offset`` comes from the model)."""
    sig = inspect.signature(cls.__init__)
    return {name: p.default for name, p in sig.parameters.items()
            if p.kind is p.KEYWORD_ONLY and name != "offset"}


class _FilterBlock(PythonBlock):
    filter_class: ClassVar[type[KalmanFilter]] = KalmanFilter
    inputs: ClassVar[dict[str, float]] = {"z": 0.0}
    outputs: ClassVar[dict[str, float]] = {"estimate": 0.0, "variance": 0.0, "innovation": 0.0,
                                           "r_hat": 0.0, "b_k": math.nan}
    direct_feedthrough: ClassVar[bool] = True

    def initialize(self, t0: float) -> None:
        model = self.p["model"]
        if not isinstance(model, StateSpace):
            raise ModelError(f"{type(self).__name__}: parameter 'model' must be a StateSpace, got {type(model).__name__}")
        options = {k: self.p[k] for k in _options(self.filter_class)}
        self.filter = self.filter_class.from_model(model, **options)
        self._t0 = float(t0)
        self._period = model.dt
        self._samples = 0
        self._publish()

    def _publish(self) -> None:
        f = self.filter
        self.values.update(estimate=f.estimate, variance=f.variance, innovation=f.innovation,
                           r_hat=f.R, b_k=f.b)
        if "lambda" in self.outputs:
            self.values["lambda"] = f.fading

    def step(self, t: float, dt: float) -> None:
        if not hasattr(self, "filter"):
            raise ModelError(f"{type(self).__name__}: step() before initialize()")
        period = self._period
        if period is None:
            due = 1
        else:
            if dt > period * (1 + _TIME_SLACK):
                raise ModelError(f"{type(self).__name__}: step {dt} s is longer than the model's sample "
                                 f"period {period} s; the filter would skip samples")
            due = math.floor((t + dt - self._t0) / period + _TIME_SLACK) - self._samples
        if due > 0:
            self.filter.step(self["z"])
            self._samples += due
            self._publish()


class KalmanFilterBlock(_FilterBlock):
    """:class:`~estimator.kalman.KalmanFilter` as a block; parameter ``model``."""

    filter_class = KalmanFilter
    parameters: ClassVar[dict[str, Any]] = {"model": None, **_options(KalmanFilter)}


class SageHusaBlock(_FilterBlock):
    """:class:`~estimator.adaptive.SageHusaFilter` as a block; parameters ``model, b, r_min, r_max``."""

    filter_class = SageHusaFilter
    parameters: ClassVar[dict[str, Any]] = {"model": None, **_options(SageHusaFilter)}


class AdaptiveKalmanBlock(_FilterBlock):
    r""":class:`~estimator.adaptive.AdaptiveKalmanFilter` as a block.

    Parameters ``model, b, r_min, r_max, b_min, threshold, smoothing, rho, beta, gate``; outputs
    those of the other blocks and ``lambda``, the fading factor :math:`\lambda_k`.
    """

    filter_class = AdaptiveKalmanFilter
    outputs: ClassVar[dict[str, float]] = {**_FilterBlock.outputs, "lambda": 1.0}
    parameters: ClassVar[dict[str, Any]] = {"model": None, **_options(AdaptiveKalmanFilter)}
