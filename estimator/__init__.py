"""Accelerometer error models and adaptive Kalman filters, offline and as co-simulation blocks.

- :mod:`estimator.series`: load a column (CSV/Parquet), block averaging, differencing.
- :mod:`estimator.stationarity`: runs test, ADF, KPSS.
- :mod:`estimator.identify`: ARIMA order selection (AIC/BIC), fit, Ljung–Box, state space.
- :mod:`estimator.kalman`, :mod:`estimator.adaptive`: the standard, Sage–Husa and our adaptive filter.
- :mod:`estimator.blocks`: the filters as :class:`cosim.block.PythonBlock` blocks.
- ``python -m estimator identify|filter``: the command line (:mod:`estimator.cli`).
"""

from estimator.adaptive import AdaptiveKalmanFilter, SageHusaFilter
from estimator.identify import ArimaModel, fit_arima, identify
from estimator.kalman import FilterResult, KalmanFilter
from estimator.series import Series, block_average, load_series
from estimator.statespace import StateSpace, arima_state_space
from estimator.stationarity import runs_test, stationarity

__all__ = ["AdaptiveKalmanFilter", "ArimaModel", "FilterResult", "KalmanFilter", "SageHusaFilter", "Series",
           "StateSpace", "arima_state_space", "block_average", "fit_arima", "identify", "load_series",
           "runs_test", "stationarity"]
