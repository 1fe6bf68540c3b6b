"""Seeded white-noise sources."""

from __future__ import annotations

from typing import Any

import numpy as np

from cosim.block import PythonBlock

__all__ = ["WhiteNoise"]


class WhiteNoise(PythonBlock):
    r"""Gaussian white noise, one independent sample per step and output, held over the step.

    :math:`y_k = \mu + \sigma\, n_k`, :math:`n_k \sim \mathcal N(0, 1)` i.i.d. A band-limited
    continuous white noise of power spectral density :math:`S` sampled at step :math:`h`
    has :math:`\sigma = \sqrt{S / h}`; give ``psd`` instead of ``sigma`` for that.

    Deterministic: the samples depend only on ``seed`` (numpy PCG64); when ``seed`` is not
    given, the master derives it from the scenario seed and the slave name. Events may change
    ``sigma`` or ``mean`` during a run (a noise level step).

    Parameters
    ----------
    seed : int, optional
    sigma : float
        Standard deviation of each sample.
    psd : float, optional
        Power spectral density; overrides ``sigma`` as :math:`\sqrt{S/h}`.
    mean : float
    names : list of str
        Output names (default ``["y"]``), e.g. the noise inputs of an FMU.
    """

    inputs: dict[str, float] = {}
    outputs = {"y": 0.0}
    parameters = {"seed": None, "sigma": 1.0, "psd": None, "mean": 0.0, "names": ["y"]}
    direct_feedthrough = False

    def __init__(self, **parameters: Any) -> None:
        super().__init__(**parameters)
        names = list(self.p["names"])
        if not names or len(set(names)) != len(names):
            raise ValueError(f"WhiteNoise: names must be distinct and not empty, got {names}")
        self.outputs = {n: 0.0 for n in names}
        self.values = dict(self.outputs)
        self._names = names

    def initialize(self, t0: float) -> None:
        self._rng = np.random.Generator(np.random.PCG64(self.p["seed"]))
        self._draw(None)

    def _draw(self, dt: float | None) -> None:
        p = self.p
        sigma = p["sigma"]
        if p["psd"] is not None and dt:
            sigma = float(np.sqrt(p["psd"] / dt))
        x = p["mean"] + sigma * self._rng.standard_normal(len(self._names))
        for n, v in zip(self._names, x.tolist()):
            self.values[n] = v

    def step(self, t: float, dt: float) -> None:
        self._draw(dt)
