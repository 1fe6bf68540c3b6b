"""Results of a run: the recorded trajectories with their metadata, and their conversions."""

from __future__ import annotations

import csv
import json
import logging
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from cosim.matv4 import read_dymola_mat, write_dymola_mat

__all__ = ["Result", "load_result"]

log = logging.getLogger(__name__)


@dataclass
class Result:
    """Recorded trajectories of a co-simulation.

    Attributes
    ----------
    time_ns : ndarray of int64
        Recording times in integer nanoseconds.
    names : list of str
        Column names ``"slave.variable"``.
    data : ndarray, shape (len(time_ns), len(names))
    meta : list of dict
        Per column: ``slave``, ``unit``, ``description``, ``causality``, ``type``.
    parameters : dict
        Parameters and start values of every slave, ``"slave.name" -> value``.
    info : dict
        Provenance: scenario path, seed, times, order, status (``"completed"``,
        ``"terminated"`` or ``"failed"``), error message, applied events.
    statistics : cosim.observers.RunStatistics or None
    """

    time_ns: np.ndarray
    names: list[str]
    data: np.ndarray
    meta: list[dict[str, str]] = field(default_factory=list)
    parameters: dict[str, Any] = field(default_factory=dict)
    info: dict[str, Any] = field(default_factory=dict)
    statistics: Any = None

    # --- access -----------------------------------------------------------------------------
    @property
    def time(self) -> np.ndarray:
        """Recording times in seconds (float)."""
        return self.time_ns / 1e9

    @property
    def status(self) -> str:
        return self.info.get("status", "completed")

    def __getitem__(self, name: str) -> np.ndarray:
        if name == "time":
            return self.time
        try:
            return self.data[:, self.names.index(name)]
        except ValueError:
            from cosim.system import suggest

            raise KeyError(f"no recorded variable {name!r}{suggest(name, self.names)}") from None

    def __contains__(self, name: str) -> bool:
        return name in self.names

    def __len__(self) -> int:
        return len(self.time_ns)

    def unit(self, name: str) -> str:
        return self.meta[self.names.index(name)].get("unit", "") if self.meta else ""

    # --- conversions ------------------------------------------------------------------------
    def to_pandas(self):
        """DataFrame with one column per variable and the time in seconds as index ``time``.

        Units and descriptions are in ``df.attrs["units"]`` / ``df.attrs["descriptions"]``.
        """
        import pandas as pd

        df = pd.DataFrame(self.data, columns=list(self.names), index=pd.Index(self.time, name="time"))
        df.attrs["units"] = {n: m.get("unit", "") for n, m in zip(self.names, self.meta)}
        df.attrs["descriptions"] = {n: m.get("description", "") for n, m in zip(self.names, self.meta)}
        df.attrs["info"] = {k: v for k, v in self.info.items() if isinstance(v, (str, int, float, bool))}
        return df

    def to_csv(self, path: str | Path) -> Path:
        """Write the FMI cross-check CSV: comma separated, ``"time"`` first, quoted names,
        no unit row, booleans as 0/1, integers as integers, 17 significant digits (lossless round trip)."""
        path = Path(path)
        whole = [m.get("type") in ("Boolean", "Integer") for m in self.meta] if self.meta else [False] * len(self.names)
        with open(path, "w", newline="") as f:
            w = csv.writer(f, quoting=csv.QUOTE_NONE, escapechar="\\", lineterminator="\n")
            f.write(",".join(['"time"', *['"' + n.replace('"', '""') + '"' for n in self.names]]) + "\n")
            for t, row in zip(self.time, self.data):
                w.writerow([repr(float(t)), *[str(int(v)) if b and v == v else repr(float(v)) for v, b in zip(row, whole)]])
        return path

    def to_parquet(self, path: str | Path) -> Path:
        """Write Parquet (pyarrow): ``time`` (s) and ``time_ns`` columns, then the variables;
        units, descriptions and provenance in the schema metadata."""
        import pyarrow as pa
        import pyarrow.parquet as pq

        path = Path(path)
        cols = {"time": pa.array(self.time), "time_ns": pa.array(self.time_ns)}
        for j, n in enumerate(self.names):
            cols[n] = pa.array(self.data[:, j])
        table = pa.table(cols)
        meta = {b"cosim.meta": json.dumps(dict(zip(self.names, self.meta))).encode(),
                b"cosim.info": json.dumps(self.info, default=str).encode(),
                b"cosim.parameters": json.dumps(self.parameters, default=str).encode()}
        pq.write_table(table.replace_schema_metadata({**(table.schema.metadata or {}), **meta}), path)
        return path

    def to_mat(self, path: str | Path) -> Path:
        """Write a MAT v4 file in the Dymola format (see :mod:`cosim.matv4`).

        Numeric parameters go into ``data_1``; descriptions carry the unit as ``"text [unit]"``.
        """
        descs = []
        for m in self.meta or [{}] * len(self.names):
            d = m.get("description", "")
            descs.append(f"{d} [{m['unit']}]" if m.get("unit") else d)
        params = {k: (float(v), "parameter") for k, v in self.parameters.items()
                  if isinstance(v, (int, float)) and not isinstance(v, bool) and k not in self.names}
        return write_dymola_mat(path, self.time, self.names, descs, self.data, params)

    def save(self, path: str | Path, fmt: str | None = None) -> Path:
        """Write in the format given by ``fmt`` or the suffix (csv, parquet, mat)."""
        path = Path(path)
        fmt = (fmt or path.suffix.lstrip(".")).lower()
        writers = {"csv": self.to_csv, "parquet": self.to_parquet, "mat": self.to_mat}
        if fmt not in writers:
            raise ValueError(f"unknown result format {fmt!r}; use one of {', '.join(writers)}")
        return writers[fmt](path)

    def plot(self, path: str | Path | None = None, variables: Sequence[str] | None = None, *, title: str | None = None):
        """Plot variables against time, one axis per variable (at most 8 by default).

        Parameters
        ----------
        path : path-like, optional
            Write a PNG there.
        variables : sequence of str, optional
            Names to plot (default: the first 8 recorded).

        Returns
        -------
        matplotlib.figure.Figure
        """
        import matplotlib

        matplotlib.use("Agg", force=False)
        from matplotlib.figure import Figure

        names = list(variables) if variables else self.names[:8]
        fig = Figure(figsize=(8, 1.8 * max(1, len(names)) + 0.6), layout="constrained")
        axes = fig.subplots(max(1, len(names)), 1, sharex=True, squeeze=False)[:, 0]
        for ax, n in zip(axes, names):
            ax.plot(self.time, self[n], lw=1.0)
            u = self.unit(n)
            ax.set_ylabel(f"{n}\n[{u}]" if u else n, fontsize=8)
            ax.grid(True, alpha=0.3)
        axes[-1].set_xlabel("time [s]")
        fig.suptitle(title or self.info.get("title", ""), fontsize=10)
        if path is not None:
            fig.savefig(path, dpi=110)
        return fig


def load_result(path: str | Path) -> Result:
    """Read a result written by :meth:`Result.save` (csv, parquet or Dymola mat)."""
    path = Path(path)
    fmt = path.suffix.lstrip(".").lower()
    if fmt == "csv":
        import pandas as pd

        df = pd.read_csv(path)
        t = df["time"].to_numpy(float)
        names = [c for c in df.columns if c != "time"]
        return Result(np.round(t * 1e9).astype(np.int64), names, df[names].to_numpy(float))
    if fmt == "parquet":
        import pyarrow.parquet as pq

        table = pq.read_table(path)
        md = table.schema.metadata or {}
        names = [c for c in table.column_names if c not in ("time", "time_ns")]
        meta_map = json.loads(md.get(b"cosim.meta", b"{}"))
        data = np.column_stack([table[n].to_numpy() for n in names]) if names else np.zeros((table.num_rows, 0))
        return Result(table["time_ns"].to_numpy(), names, data, [meta_map.get(n, {}) for n in names],
                      json.loads(md.get(b"cosim.parameters", b"{}")), json.loads(md.get(b"cosim.info", b"{}")))
    if fmt == "mat":
        time, values, desc = read_dymola_mat(path)
        names = [n for n in values if n != "Time" and desc.get(n) != "parameter"]
        data = np.column_stack([values[n] for n in names]) if names else np.zeros((len(time), 0))
        return Result(np.round(time * 1e9).astype(np.int64), names, data)
    raise ValueError(f"unknown result format {fmt!r} of {path}")
