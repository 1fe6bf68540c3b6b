"""The runs table of a sweep folder: a journal appended as runs finish, and ``runs.parquet``.

Every finished run is appended to ``runs.jsonl`` at once (one JSON line, flushed), so a sweep
killed mid-way loses only the runs in flight; ``runs.parquet`` is rewritten from it (aside,
then renamed) every few seconds and at the end. A re-run reads the journal (or, without one,
``runs.parquet``) to know which keys are done.
"""

from __future__ import annotations

import json
import os
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import pandas as pd

from experiments.sweep.spec import RESERVED

__all__ = ["RunsTable", "read_runs", "TAIL_COLUMNS"]

#: Columns after the parameters, seed and metrics.
TAIL_COLUMNS = [c for c in RESERVED if c != "seed"]

_FLUSH_EVERY = 2.0  # seconds between rewrites of runs.parquet during a sweep


def read_runs(out: str | Path) -> list[dict[str, Any]]:
    """Rows recorded in a sweep folder (journal first, else ``runs.parquet``), oldest first."""
    out = Path(out)
    journal = out / "runs.jsonl"
    if journal.is_file():
        rows = []
        for line in journal.read_text().splitlines():
            try:
                rows.append(json.loads(line))
            except json.JSONDecodeError:  # the last line of a killed sweep may be cut short
                continue
        return rows
    if (out / "runs.parquet").is_file():
        return pd.read_parquet(out / "runs.parquet").to_dict("records")
    return []


class RunsTable:
    """Rows of the runs of one sweep, keyed by run key.

    Parameters
    ----------
    out : path
        The sweep folder.
    parameters : sequence of str
        Swept parameter names (the first columns, in file order).
    metrics : sequence of str
        Metric names known in advance (a study function's appear as they arrive).
    keys : sequence of str
        The run keys of the sweep, in design order; rows of other keys are stale and dropped.
    """

    def __init__(self, out: str | Path, parameters: Sequence[str], metrics: Sequence[str], keys: Sequence[str]) -> None:
        self.out = Path(out)
        self.out.mkdir(parents=True, exist_ok=True)
        self.parameters = list(parameters)
        self.metrics = list(metrics)
        self.order = {k: i for i, k in enumerate(keys)}
        self.rows: dict[str, dict[str, Any]] = {}
        for row in read_runs(self.out):
            if row.get("key") in self.order:
                self.rows[row["key"]] = row
                self._learn(row)
        self._journal = None
        self._flushed = 0.0

    def _learn(self, row: dict[str, Any]) -> None:
        reserved = {*self.parameters, *RESERVED}
        self.metrics += [k for k in row if k not in reserved and k not in self.metrics]

    def status(self, key: str) -> str | None:
        """``ok``, ``failed``, ``timeout`` or None (not run yet)."""
        row = self.rows.get(key)
        return row["status"] if row else None

    def add(self, row: dict[str, Any]) -> None:
        """Record a finished run (journal now, ``runs.parquet`` at most every few seconds)."""
        self.rows[row["key"]] = row
        self._learn(row)
        if self._journal is None:
            self._journal = open(self.out / "runs.jsonl", "a")
        self._journal.write(json.dumps(row, default=str) + "\n")
        self._journal.flush()
        if time.monotonic() - self._flushed > _FLUSH_EVERY:
            self.write()

    def frame(self) -> pd.DataFrame:
        """The table in design order: parameters, ``seed``, metrics, then :data:`TAIL_COLUMNS`."""
        rows = sorted(self.rows.values(), key=lambda r: self.order[r["key"]])
        columns = [*self.parameters, "seed", *self.metrics, *TAIL_COLUMNS]
        df = pd.DataFrame(rows, columns=columns)
        for m in self.metrics:
            df[m] = pd.to_numeric(df[m], errors="coerce").astype(float)
        df["error"] = df["error"].fillna("").astype(str)
        return df

    def write(self) -> pd.DataFrame:
        """Rewrite ``runs.parquet`` (aside, then renamed) and return the table."""
        df = self.frame()
        tmp = self.out / ".runs.parquet.tmp"
        df.to_parquet(tmp, index=False)
        os.replace(tmp, self.out / "runs.parquet")
        self._flushed = time.monotonic()
        return df

    def close(self) -> pd.DataFrame:
        """Write the final table and compact the journal to the current rows."""
        if self._journal is not None:
            self._journal.close()
            self._journal = None
        df = self.write()
        tmp = self.out / ".runs.jsonl.tmp"
        with open(tmp, "w") as f:
            for row in sorted(self.rows.values(), key=lambda r: self.order[r["key"]]):
                f.write(json.dumps(row, default=str) + "\n")
        os.replace(tmp, self.out / "runs.jsonl")
        return df
