"""Results of a run: the recorded trajectories with their metadata, and their conversions."""

from __future__ import annotations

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
        Numbers as floats; NaN in the columns of ``text``.
    meta : list of dict
        Per column: ``slave``, ``unit``, ``description``, ``causality``, ``type``.
    parameters : dict
        Parameters and start values of every slave, ``"slave.name" -> value``.
    info : dict
        Provenance: scenario path, seed, times, order, status (``"completed"``,
        ``"terminated"`` or ``"failed"``), error message, applied events.
    statistics : cosim.observers.RunStatistics or None
    text : dict of str to ndarray of object
        The String (``str``) and Binary (``bytes``) columns by name; ``result[name]`` gives them.
    """

    time_ns: np.ndarray
    names: list[str]
    data: np.ndarray
    meta: list[dict[str, str]] = field(default_factory=list)
    parameters: dict[str, Any] = field(default_factory=dict)
    info: dict[str, Any] = field(default_factory=dict)
    statistics: Any = None
    text: dict[str, np.ndarray] = field(default_factory=dict)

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
        if name in self.text:
            return self.text[name]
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
        for n, column in self.text.items():
            df[n] = column
        df.attrs["units"] = {n: m.get("unit", "") for n, m in zip(self.names, self.meta)}
        df.attrs["descriptions"] = {n: m.get("description", "") for n, m in zip(self.names, self.meta)}
        df.attrs["info"] = {k: v for k, v in self.info.items() if isinstance(v, (str, int, float, bool))}
        return df

    def to_csv(self, path: str | Path) -> Path:
        """Write the FMI cross-check CSV: comma separated, ``"time"`` first, quoted names,
        no unit row, booleans as 0/1, integers as integers, 17 significant digits (lossless round trip).

        Strings are quoted (``""`` for a quote inside); Binary values are quoted hexadecimal with
        a ``0x`` prefix (:func:`load_result` reads both back as strings).
        """
        path = Path(path)
        whole = [m.get("type") in ("Boolean", "Integer") for m in self.meta] if self.meta else [False] * len(self.names)
        cells = [self._text_cells(n) if n in self.text else None for n in self.names]
        with open(path, "w", newline="") as f:
            f.write(",".join(['"time"', *[_quote(n) for n in self.names]]) + "\n")
            for i, (t, row) in enumerate(zip(self.time, self.data)):
                f.write(",".join([repr(float(t)), *[c[i] if c is not None else str(int(v)) if b and v == v else repr(float(v))
                                                    for v, b, c in zip(row, whole, cells)]]) + "\n")
        return path

    def _text_cells(self, name: str) -> list[str]:
        return [_quote("0x" + v.hex() if isinstance(v, (bytes, bytearray)) else "" if v is None else str(v))
                for v in self.text[name]]

    def to_parquet(self, path: str | Path) -> Path:
        """Write Parquet (pyarrow): ``time`` (s) and ``time_ns`` columns, then the variables;
        units, descriptions and provenance in the schema metadata."""
        import pyarrow as pa
        import pyarrow.parquet as pq

        path = Path(path)
        cols = {"time": pa.array(self.time), "time_ns": pa.array(self.time_ns)}
        for j, n in enumerate(self.names):
            cols[n] = pa.array(list(self.text[n])) if n in self.text else pa.array(self.data[:, j])
        table = pa.table(cols)
        meta = {b"cosim.meta": json.dumps(dict(zip(self.names, self.meta))).encode(),
                b"cosim.info": json.dumps(self.info, default=str).encode(),
                b"cosim.parameters": json.dumps(self.parameters, default=str).encode()}
        pq.write_table(table.replace_schema_metadata({**(table.schema.metadata or {}), **meta}), path)
        return path

    def to_mat(self, path: str | Path) -> Path:
        """Write a MAT v4 file in the Dymola format (see :mod:`cosim.matv4`).

        Numeric parameters go into ``data_1``; descriptions carry the unit as ``"text [unit]"``.
        The format holds numbers only: String and Binary columns are left out (with a warning).
        """
        keep = [j for j, n in enumerate(self.names) if n not in self.text]
        if len(keep) < len(self.names):
            log.warning("MAT v4 holds numbers only: %s not written to %s", ", ".join(self.text), path)
        meta = self.meta or [{}] * len(self.names)
        descs = []
        for j in keep:
            d = meta[j].get("description", "")
            descs.append(f"{d} [{meta[j]['unit']}]" if meta[j].get("unit") else d)
        params = {k: (float(v), "parameter") for k, v in self.parameters.items()
                  if isinstance(v, (int, float)) and not isinstance(v, bool) and k not in self.names}
        return write_dymola_mat(path, self.time, [self.names[j] for j in keep], descs, self.data[:, keep], params)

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
            Names to plot (default: the first 8 recorded numbers).

        Returns
        -------
        matplotlib.figure.Figure
        """
        import matplotlib

        matplotlib.use("Agg", force=False)
        from matplotlib.figure import Figure

        names = list(variables) if variables else [n for n in self.names if n not in self.text][:8]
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


def _quote(text: str) -> str:
    return '"' + text.replace('"', '""') + '"'


def load_result(path: str | Path) -> Result:
    """Read a result written by :meth:`Result.save` (csv, parquet or Dymola mat)."""
    path = Path(path)
    fmt = path.suffix.lstrip(".").lower()
    if fmt == "csv":
        import pandas as pd

        df = pd.read_csv(path, keep_default_na=False, na_values=["nan", "NaN"])
        t = df["time"].to_numpy(float)
        names = [c for c in df.columns if c != "time"]
        text = {n: df[n].to_numpy(object) for n in names if not pd.api.types.is_numeric_dtype(df[n])}
        data = np.column_stack([np.full(len(df), np.nan) if n in text else df[n].to_numpy(float) for n in names]) \
            if names else np.zeros((len(df), 0))
        return Result(np.round(t * 1e9).astype(np.int64), names, data, text=text)
    if fmt == "parquet":
        import pyarrow as pa
        import pyarrow.parquet as pq

        table = pq.read_table(path)
        md = table.schema.metadata or {}
        names = [c for c in table.column_names if c not in ("time", "time_ns")]
        meta_map = json.loads(md.get(b"cosim.meta", b"{}"))
        text = {n: np.array(table[n].to_pylist(), dtype=object) for n in names
                if pa.types.is_string(table[n].type) or pa.types.is_binary(table[n].type)}
        data = np.column_stack([np.full(table.num_rows, np.nan) if n in text else table[n].to_numpy() for n in names]) \
            if names else np.zeros((table.num_rows, 0))
        return Result(table["time_ns"].to_numpy(), names, data, [meta_map.get(n, {}) for n in names],
                      json.loads(md.get(b"cosim.parameters", b"{}")), json.loads(md.get(b"cosim.info", b"{}")), text=text)
    if fmt == "mat":
        time, values, desc = read_dymola_mat(path)
        names = [n for n in values if n != "Time" and desc.get(n) != "parameter"]
        data = np.column_stack([values[n] for n in names]) if names else np.zeros((len(time), 0))
        return Result(np.round(time * 1e9).astype(np.int64), names, data)
    raise ValueError(f"unknown result format {fmt!r} of {path}")
