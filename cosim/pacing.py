"""Soft real-time pacing: sleep until the wall clock catches up with simulated time.

As in OMSimulator ``--realTime`` and libcosim's target real-time factor, the clock starts
after initialization; a base step that ends after its wall-clock deadline counts as a miss
and the pacer does not try to catch up by skipping work (soft real time).
"""

from __future__ import annotations

import time

__all__ = ["RealTimePacer"]


class RealTimePacer:
    """Pace base steps to ``factor`` × real time (1.0 = real time, 2.0 = twice as fast).

    Parameters
    ----------
    factor : float
        Target real-time factor (simulated seconds per wall second).
    step_ns : int
        Base step.
    """

    def __init__(self, factor: float, step_ns: int) -> None:
        if not factor > 0:
            raise ValueError(f"real-time factor must be positive, got {factor}")
        self.factor = float(factor)
        self._wall_per_step = step_ns / 1e9 / self.factor
        self.misses = 0
        self.max_lateness = 0.0
        self._t0 = 0.0

    def start(self) -> None:
        """Start the wall clock (after initialization)."""
        self._t0 = time.perf_counter()

    def wait(self, steps_done: int) -> None:
        """Called after ``steps_done`` base steps: count a miss or sleep until due."""
        deadline = self._t0 + steps_done * self._wall_per_step
        now = time.perf_counter()
        late = now - deadline
        if late > 0:
            self.misses += 1
            if late > self.max_lateness:
                self.max_lateness = late
            return
        if -late > 2e-4:
            time.sleep(-late - 1e-4)
        while time.perf_counter() < deadline:  # short spin for sub-0.1 ms precision
            pass
