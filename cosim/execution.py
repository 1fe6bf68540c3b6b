"""The execution: ties a system, the algorithm, observers, manipulators and pacing together."""

from __future__ import annotations

import logging
import time
import zlib
from collections.abc import Sequence
from typing import Any

import numpy as np

from cosim.algorithm import FixedStepAlgorithm
from cosim.loops import LoopOptions
from cosim.errors import ScenarioError, SlaveError
from cosim.manipulators import Event, ScheduledEvents
from cosim.observers import Progress, Recorder, RunStatistics, select_variables
from cosim.pacing import RealTimePacer
from cosim.results import Result
from cosim.system import System
from cosim.timebase import format_seconds

__all__ = ["Execution", "slave_seed"]

log = logging.getLogger(__name__)


def slave_seed(seed: int, name: str) -> int:
    """Seed of one slave, derived from the run seed and the slave name (stable across runs)."""
    return int(np.random.SeedSequence([int(seed) & 0xFFFFFFFFFFFFFFFF, zlib.crc32(name.encode())]).generate_state(1, np.uint64)[0] >> 1)


class Execution:
    """Run a :class:`System` from ``start_ns`` to ``stop_ns``.

    Parameters
    ----------
    system : System
    start_ns, stop_ns : int
        Run interval; ``stop_ns - start_ns`` must be a whole number of base steps.
    output_interval_ns : int, optional
        Recording interval, a multiple of the base step (default: the base step).
    outputs : sequence of str, optional
        Variables or glob patterns to record (default: every input and output).
    events : sequence of Event, optional
    seed : int
        Run seed; each slave gets :func:`slave_seed` ``(seed, name)``.
    real_time : bool or float
        False: as fast as possible; True: real time; a number: that real-time factor.
    progress : bool
        Show a tqdm progress bar.
    info : dict, optional
        Provenance copied into the result.
    outputs_where : str, optional
        Location of the scenario's outputs table, for errors.
    loops : LoopOptions, optional
        How algebraic loops are solved (default: Newton); per-loop counts are in the
        result's ``info["loop_statistics"]``.
    """

    def __init__(
        self,
        system: System,
        start_ns: int,
        stop_ns: int,
        *,
        output_interval_ns: int | None = None,
        outputs: Sequence[str] | None = None,
        events: Sequence[Event] = (),
        seed: int = 0,
        real_time: bool | float = False,
        progress: bool = False,
        info: dict[str, Any] | None = None,
        outputs_where: str | None = None,
        loops: LoopOptions | None = None,
    ) -> None:
        h = system.step_ns
        if stop_ns <= start_ns:
            raise ScenarioError(f"stop time {format_seconds(stop_ns)} must be after start time {format_seconds(start_ns)}")
        if (stop_ns - start_ns) % h:
            raise ScenarioError(f"the run length {format_seconds(stop_ns - start_ns)} is not a whole number of "
                                f"communication steps {format_seconds(h)}")
        interval = output_interval_ns or h
        if interval % h:
            raise ScenarioError(f"output interval {format_seconds(interval)} is not a whole multiple of the "
                                f"communication step {format_seconds(h)}", outputs_where)
        self.system = system
        self.start_ns, self.stop_ns = start_ns, stop_ns
        self.n_steps = (stop_ns - start_ns) // h
        self.events = ScheduledEvents(system, events, start_ns, stop_ns)
        self.record_names = select_variables(system, outputs, outputs_where)
        self.recorder = Recorder(system, self.record_names, interval // h, self.n_steps)
        self.seed = seed
        self.real_time = real_time
        self.progress = progress
        self.info = dict(info or {})
        self.algorithm = FixedStepAlgorithm(system)
        self.algorithm.loop_options = loops or LoopOptions()

    # ------------------------------------------------------------------------------------------
    def run(self) -> Result:
        """Set up, initialize and step every slave; return the recorded result.

        Raises
        ------
        SlaveError
            When a slave fails; ``exc.result`` holds what was recorded up to then.
        """
        sysm, alg, rec = self.system, self.algorithm, self.recorder
        stats = RunStatistics()
        t_init = time.perf_counter()
        started: list = []
        k = 0
        status, error = "completed", None
        try:
            for name in sysm.order:
                s = sysm.by_name[name]
                started.append(s)
                s.setup(self.start_ns, self.stop_ns, slave_seed(self.seed, name))
            alg.prepare()
            rec.prepare()
            for name in sysm.order:
                sysm.by_name[name].initialize()
            alg.publish_all()
            alg.start_time = self.start_ns / 1e9
            alg.transfer_all()
            self._params = self._parameter_values()
            rec.record(self.start_ns)
            stats.init_time = time.perf_counter() - t_init
            k = self._loop(stats)
            if alg.stop_requested:
                status = "terminated"
                who = sysm.by_name[alg.stop_requested]
                at = who.stopped_at if who.stopped_at is not None else (self.start_ns + k * sysm.step_ns) / 1e9
                self.info.update(terminated_by=who.name, termination_time=at)
                log.info("slave %r asked to stop at t = %.9g s", who.name, at)
        except SlaveError as exc:
            status, error = "failed", exc
            log.error("run stopped: %s", exc)
        finally:
            for s in started:
                try:
                    s.terminate()
                except Exception as exc:  # terminate must not hide the original error
                    log.warning("terminating %s failed: %s", s.name, exc)
        result = self._result(stats, k, status, error)
        if error is not None:
            error.result = result
            raise error
        return result

    def _loop(self, stats: RunStatistics) -> int:
        alg, rec, events = self.algorithm, self.recorder, self.events
        h, t0, n = self.system.step_ns, self.start_ns, self.n_steps
        every = rec.interval_steps
        progress = Progress(n, h, self.progress)
        pstep = progress.interval_steps if progress.enabled else n + 1
        pacer = None
        if self.real_time:
            factor = 1.0 if self.real_time is True else float(self.real_time)
            pacer = RealTimePacer(factor, h)
            stats.target_real_time_factor = factor
        event_steps = sorted(events.by_step)
        wall0, cpu0 = time.perf_counter(), time.thread_time()
        if pacer:
            pacer.start()
        k = 0
        try:
            while k < n:
                if event_steps and event_steps[0] == k:
                    events.apply(event_steps.pop(0))
                # as far as the next step that needs Python here: paced, recorded, an event, progress
                stop = k + 1 if pacer is not None else min(n, (k // every + 1) * every, (k // pstep + 1) * pstep,
                                                            event_steps[0] if event_steps else n)
                k += alg.advance(k, t0 + k * h, stop - k)
                if k % every == 0 or k == n:
                    rec.record(t0 + k * h)
                if pacer is not None:
                    pacer.wait(k)
                if k % pstep == 0:
                    progress.update(k)
                if alg.stop_requested:
                    rec.record(t0 + k * h)
                    break
        finally:
            stats.wall_time = time.perf_counter() - wall0
            stats.cpu_time = time.thread_time() - cpu0
            alg.collect_timing()
            k = alg.steps_done
            stats.steps = k
            progress.update(k)
            progress.close()
            if pacer is not None:
                stats.deadline_misses, stats.max_lateness = pacer.misses, pacer.max_lateness
            self._steps_done = k
        return k

    def _parameter_values(self) -> dict[str, Any]:
        params = {}
        for s in self.system.slaves:
            for n, v in s.variables.items():
                if v.is_parameter:
                    try:
                        value = s.get(n)
                    except Exception:  # a parameter that cannot be read is left out of the metadata
                        continue
                    if isinstance(value, (int, float, str, bool)):
                        params[f"{s.name}.{n}"] = value
        return params

    def _result(self, stats: RunStatistics, k: int, status: str, error: SlaveError | None) -> Result:
        sysm, rec = self.system, self.recorder
        k = getattr(self, "_steps_done", k)
        stats.steps = k
        stats.simulated_time = k * sysm.step_ns / 1e9
        stats.real_time_factor = stats.simulated_time / stats.wall_time if stats.wall_time > 0 else float("nan")
        stats.cpu_real_time_factor = stats.simulated_time / stats.cpu_time if stats.cpu_time > 0 else float("nan")
        for e in self.algorithm.entries:
            stats.per_slave[e.slave.name] = {
                "steps": e.steps, "time": e.busy_ns / 1e9,
                "share": (e.busy_ns / 1e9 / stats.wall_time) if stats.wall_time > 0 else float("nan"),
                "us_per_step": e.busy_ns / 1e3 / e.steps if e.steps else float("nan"),
                **e.slave.statistics(),
            }
        params = getattr(self, "_params", {})
        info = {**self.info, "status": status, "start_time": self.start_ns / 1e9, "stop_time": self.stop_ns / 1e9,
                "step_size": sysm.step_ns / 1e9, "seed": self.seed, "order": list(sysm.order),
                "algebraic_loops": [labels for _, labels in sysm.loops],
                "loop_statistics": [solver.statistics() for solver in getattr(self.algorithm, "loop_solvers", {}).values()],
                "multiples": dict(sysm.multiples), "events_applied": [(t / 1e9, v, val) for t, v, val in self.events.applied]}
        if error is not None:
            info["error"] = str(error)
            info["error_time"] = error.time
        r = rec.rows
        return Result(rec.time_ns[:r].copy(), list(rec.names), rec.data[:r].copy(), rec.metadata(), params, info, stats,
                      {n: column[:r].copy() for n, column in rec.text.items()})
