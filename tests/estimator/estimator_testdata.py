"""Known model coefficients for the estimator tests (a uniquely named module, importable from tests)."""

#: The ARMA(3,1) used throughout: roots of 1 - 0.6L + 0.4L^2 - 0.3L^3 have modulus ~1.5 (stationary),
#: theta = 0.5 (invertible). statsmodels' sign convention. Defined once, with the trials that the docs
#: print (estimator.trials).
from estimator.trials import AR, MA

__all__ = ["AR", "MA"]
