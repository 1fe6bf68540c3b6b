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

    _BATCH = 1024  # samples drawn per channel at once (the stream depends only on the seed)

    def initialize(self, t0: float) -> None:
        self._rng = np.random.Generator(np.random.PCG64(self.p["seed"]))
        self.next_unit_samples()
        self._draw(None)

    def next_unit_samples(self) -> np.ndarray:
        """Draw the next batch of unit samples, shape ``(1024, len(names))``; row 0 is next."""
        self._z = self._rng.standard_normal((self._BATCH, len(self._names)))
        self._rows: list[list[float]] | None = None  # as Python floats, made when step() needs them
        self._row = 0
        return self._z

    def unit_samples(self) -> tuple[np.ndarray, int]:
        """The current batch of unit samples and the index of the next row to use."""
        return self._z, self._row

    def affine(self, dt: float | None) -> tuple[float, float]:
        """``(mean, sigma)`` of the samples of a step of length ``dt`` (``y = mean + sigma z``)."""
        p = self.p
        if p["psd"] is not None and dt:
            return p["mean"], (p["psd"] / dt) ** 0.5
        return p["mean"], p["sigma"]

    def _draw(self, dt: float | None) -> None:
        if self._row == self._BATCH:
            self.next_unit_samples()
        if self._rows is None:
            self._rows = self._z.tolist()
        z = self._rows[self._row]
        self._row += 1
        mean, sigma = self.affine(dt)
        values = self.values
        for n, v in zip(self._names, z):
            values[n] = mean + sigma * v

    def step(self, t: float, dt: float) -> None:
        self._draw(dt)
