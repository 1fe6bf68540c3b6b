"""Settings for every suite, applied before any test module imports numpy."""

import os

# OpenBLAS starts a thread per core and spins them on statsmodels' small Kalman-filter matrices:
# with anything else running on a 2-core machine, the ARIMA order search of
# test_estimator_identify took 220 s instead of 8.7 s. One thread is the faster choice here.
for _name in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_name, "1")
