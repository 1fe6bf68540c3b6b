"""Observers (read only): the recorder, the progress bar and the run statistics."""

from __future__ import annotations

import fnmatch
import logging
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from cosim.errors import ScenarioError
from cosim.system import System, suggest

__all__ = ["Recorder", "Progress", "RunStatistics", "select_variables"]

log = logging.getLogger(__name__)


def select_variables(system: System, patterns: Sequence[str] | None, where: str | None = None) -> list[str]:
    """Expand output patterns into ``"slave.var"`` names.

    ``None`` selects every input and output. A pattern with ``*``/``?``/``[`` is a glob over
    the non-parameter variables (``"platform.*"``); a plain name selects that variable
    whatever its causality (a parameter changed by an event, a state). Every FMI type can be
    recorded: numbers as floats, String and Binary values as they are (:class:`Recorder`).
    """
    numeric = []
    for s in system.slaves:
        for n, v in s.variables.items():
            if v.is_numeric or v.is_text:
                numeric.append((f"{s.name}.{n}", v))
    if patterns is None:
        return [r for r, v in numeric if v.causality in ("output", "input")]
    out: list[str] = []
    for p in patterns:
        if any(ch in p for ch in "*?["):
            hits = [r for r, v in numeric if not v.is_parameter and v.causality != "independent" and fnmatch.fnmatchcase(r, p)]
            if not hits:
                raise ScenarioError(f"output pattern {p!r} matches no variable", where)
        else:
            slave, var = system.variable(p, where)
            if not (var.is_numeric or var.is_text):
                raise ScenarioError(f"cannot record {p!r}: it is a {var.type} (FMI types can be recorded)", where)
            hits = [p]
        out += [h for h in hits if h not in out]
    return out


class Recorder:
    """Record variables every ``interval_steps`` base steps into a preallocated array.

    Parameters
    ----------
    system : System
    names : list of str
        ``"slave.var"`` names (from :func:`select_variables`).
    interval_steps : int
        Record every this many base steps (plus the start and the end).
    n_steps : int
        Total number of base steps, to size the buffer.

    Attributes
    ----------
    data : ndarray
        One row per record, one float column per name (NaN in the columns of ``text``).
    text : dict of str to ndarray of object
        The String (``str``) and Binary (``bytes``) columns by name.
    """

    def __init__(self, system: System, names: list[str], interval_steps: int, n_steps: int) -> None:
        self.system = system
        self.names = list(names)
        self.interval_steps = interval_steps
        rows = n_steps // interval_steps + 2
        self.data = np.full((rows, len(self.names)), np.nan)
        self.time_ns = np.zeros(rows, dtype=np.int64)
        self.rows = 0
        self._groups: list[tuple[Any, Any, np.ndarray]] = []
        self._slow: list[tuple[Any, str, int]] = []
        self._text: list[tuple[Any, str, np.ndarray]] = []
        self.text: dict[str, np.ndarray] = {}

    def prepare(self) -> None:
        """Build per-slave handles (after setup)."""
        by_slave: dict[str, list[tuple[str, int]]] = {}
        for col, ref in enumerate(self.names):
            slave, var = self.system.variable(ref)
            vname = ref.partition(".")[2]
            if var.type == "Real":
                by_slave.setdefault(slave.name, []).append((vname, col))
            elif var.is_text:
                self.text[ref] = np.empty(len(self.time_ns), dtype=object)
                self._text.append((slave, vname, self.text[ref]))
            else:
                self._slow.append((slave, vname, col))
        for sname, items in by_slave.items():
            slave = self.system.by_name[sname]
            self._groups.append((slave, slave.real_handle([n for n, _ in items]), np.array([c for _, c in items], dtype=np.intp)))

    def record(self, t_ns: int) -> None:
        """Append one row at time ``t_ns`` (skipped if that time is already recorded)."""
        r = self.rows
        if r and self.time_ns[r - 1] == t_ns:
            return
        row = self.data[r]
        for slave, handle, cols in self._groups:
            row[cols] = slave.get_reals(handle)
        for slave, vname, col in self._slow:
            value = slave.get(vname)
            if isinstance(value, int) and abs(value) > 2**53:  # Int64/UInt64 beyond a float's integers
                from cosim.errors import SlaveError

                raise SlaveError(slave.name, f"cannot record {vname} = {value} exactly (results are 64-bit floats, "
                                 "exact for integers up to 2**53)", time=t_ns / 1e9)
            row[col] = float(value)
        for slave, vname, column in self._text:
            column[r] = slave.get(vname)
        self.time_ns[r] = t_ns
        self.rows = r + 1

    def metadata(self) -> list[dict[str, str]]:
        """Unit, description, causality, type and slave of each column."""
        meta = []
        for ref in self.names:
            slave, var = self.system.variable(ref)
            meta.append({"slave": slave.name, "unit": var.unit or "", "description": var.description or "",
                         "causality": var.causality, "type": var.type})
        return meta


class Progress:
    """A tqdm progress bar in simulated seconds, updated about 200 times per run."""

    def __init__(self, n_steps: int, step_ns: int, enabled: bool) -> None:
        self.enabled = enabled
        self.interval_steps = max(1, n_steps // 200)
        self._step_s = step_ns / 1e9
        self._bar = None
        if enabled:
            from tqdm import tqdm

            self._bar = tqdm(total=round(n_steps * self._step_s, 9), unit="s", unit_scale=False, desc="cosim",
                             bar_format="{l_bar}{bar}| {n:.3f}/{total:.3f} s [{elapsed}<{remaining}]")

    def update(self, steps_done: int) -> None:
        if self._bar is not None:  # from the step count, so float increments never overshoot
            target = min(round(steps_done * self._step_s, 9), self._bar.total)
            self._bar.update(target - self._bar.n)

    def close(self) -> None:
        if self._bar is not None:
            self._bar.close()


@dataclass
class RunStatistics:
    """What a run cost.

    Attributes
    ----------
    wall_time : float
        Seconds from the first step to the end (initialization excluded).
    init_time : float
        Seconds spent in setup and initialization.
    simulated_time : float
        Simulated seconds.
    real_time_factor : float
        ``simulated_time / wall_time``.
    cpu_time, cpu_real_time_factor : float
        CPU seconds of the stepping thread over the same interval, and ``simulated_time / cpu_time``:
        what the run gives on a core of its own (the wall-clock figure includes time taken by
        other processes on a shared machine).
    steps : int
        Base steps done.
    per_slave : dict
        ``{name: {"steps": n, "time": s, "share": fraction of wall_time, "us_per_step": µs}}``
        (time includes setting inputs and reading published outputs).
    deadline_misses : int, max_lateness : float
        With real-time pacing: base steps that finished after their wall-clock deadline,
        and the worst lateness in seconds.
    """

    wall_time: float = 0.0
    init_time: float = 0.0
    simulated_time: float = 0.0
    real_time_factor: float = float("nan")
    cpu_time: float = 0.0
    cpu_real_time_factor: float = float("nan")
    steps: int = 0
    per_slave: dict[str, dict[str, float]] = field(default_factory=dict)
    deadline_misses: int = 0
    max_lateness: float = 0.0
    target_real_time_factor: float | None = None

    def as_dict(self) -> dict[str, Any]:
        return dict(self.__dict__)

    def summary(self) -> str:
        lines = [f"{self.steps} steps, {self.simulated_time:.6g} s simulated in {self.wall_time:.4g} s "
                 f"(real-time factor {self.real_time_factor:.4g}; init {self.init_time:.3g} s)"]
        for n, d in self.per_slave.items():
            lines.append(f"  {n}: {d['steps']} steps, {d['us_per_step']:.2f} µs/step, {100 * d['share']:.1f} % of wall time")
            extra = {k: v for k, v in d.items() if k not in ("steps", "time", "share", "us_per_step")}
            if extra:  # slave-specific statistics, e.g. a serial link's counters
                lines.append("    " + ", ".join(f"{k} {v:.4g}" if isinstance(v, float) else f"{k} {v}" for k, v in extra.items()))
        if self.target_real_time_factor is not None:
            lines.append(f"  real-time pacing at {self.target_real_time_factor:g}x: {self.deadline_misses} deadline misses, "
                         f"max lateness {1e3 * self.max_lateness:.3f} ms")
        return "\n".join(lines)


def now() -> float:
    """Wall clock for statistics (monotonic)."""
    return time.perf_counter()
