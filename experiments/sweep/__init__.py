"""Parameter sweeps and Monte Carlo on Dask: ``python -m experiments.sweep run FILE``.

>>> from experiments.sweep import load_sweep, run_sweep
>>> df = run_sweep("experiments/sweeps/gains.toml", workers=2)   # doctest: +SKIP

A sweep file names a scenario (or a study function), the parameters to vary, the seeds and the
metrics; :func:`run_sweep` runs every point on a dask cluster (a LocalCluster by default) and
returns the runs table, also written to ``OUT/runs.parquet`` as runs finish.
"""

from experiments.sweep.engine import default_out, run_sweep
from experiments.sweep.errors import SweepError
from experiments.sweep.spec import Metric, Parameter, Sweep, load_sweep

__all__ = ["load_sweep", "run_sweep", "SweepError", "Sweep", "Parameter", "Metric", "default_out"]
