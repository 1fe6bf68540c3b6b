"""Exceptions of the estimator package.

A caller's mistake (a bad data file, an invalid model order, matrices that do not fit) raises a
subclass of :class:`ValueError`; a failure while running (a fit that does not converge, a filter
whose state stops being finite) raises a subclass of :class:`RuntimeError`.
"""

from __future__ import annotations

__all__ = ["DataError", "ModelError", "FitError", "DivergenceError"]


class DataError(ValueError):
    """The input series cannot be used: missing column, NaNs, constant, too few samples."""


class ModelError(ValueError):
    """A model specification is invalid: order, matrix shapes, noise variances, parameters."""


class FitError(RuntimeError):
    """statsmodels failed to fit a model."""


class DivergenceError(RuntimeError):
    """A filter's state or covariance stopped being finite."""
