"""Manipulators: scheduled events that change inputs or parameters during a run.

Examples from a scenario: at t = 30 s set ``controller.mode = "levelling"``; step a sensor
bias; change a noise level. Events are applied at the start of the base step at their time,
before any slave steps, in the order they are declared.
"""

from __future__ import annotations

import logging
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from cosim.conversion import ConversionError, coerce
from cosim.errors import ScenarioError, SlaveError
from cosim.system import System
from cosim.timebase import format_seconds

__all__ = ["Event", "ScheduledEvents"]

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class Event:
    """Set ``variable`` (``"slave.var"``) to ``value`` at ``time_ns``."""

    time_ns: int
    variable: str
    value: Any
    where: str | None = None


class ScheduledEvents:
    """Validate events against a system and apply them by base-step index.

    Raises
    ------
    ScenarioError
        For an unknown variable, a target that cannot be set (an output, a fixed FMU
        parameter, an input driven by a connection), a time outside the run or off the
        communication grid, or a value of the wrong type.
    """

    def __init__(self, system: System, events: Sequence[Event], start_ns: int, stop_ns: int) -> None:
        self.by_step: dict[int, list[tuple[Any, str, Any, Event]]] = {}
        h = system.step_ns
        for ev in events:
            slave, var = system.variable(ev.variable, ev.where)
            vname = ev.variable.partition(".")[2]
            if var.causality == "input":
                if ev.variable in system.driven:
                    raise ScenarioError(f"event sets {ev.variable!r}, but that input is driven by the connection from "
                                        f"{system.driven[ev.variable].source!r}; set the source or a parameter instead", ev.where)
            elif var.is_parameter:
                if var.variability not in ("tunable",):
                    raise ScenarioError(f"event sets {ev.variable!r}, a {var.variability} parameter that cannot change "
                                        "during a run (only inputs and tunable parameters can)", ev.where)
            else:
                raise ScenarioError(f"event sets {ev.variable!r}, which is {var.causality!r}; only inputs and tunable "
                                    "parameters can be set", ev.where)
            value = _check_value(ev, var)
            if ev.time_ns > stop_ns:  # e.g. a shortened run (--stop-time): not an error
                log.info("event %s = %r at %s is after the stop time; ignored", ev.variable, ev.value, format_seconds(ev.time_ns))
                continue
            if not start_ns <= ev.time_ns:
                raise ScenarioError(f"event time {format_seconds(ev.time_ns)} is outside the run "
                                    f"[{format_seconds(start_ns)}, {format_seconds(stop_ns)}]", ev.where)
            if (ev.time_ns - start_ns) % h:
                raise ScenarioError(f"event time {format_seconds(ev.time_ns)} is not on the communication grid "
                                    f"(step {format_seconds(h)})", ev.where)
            k = (ev.time_ns - start_ns) // h
            self.by_step.setdefault(k, []).append((slave, vname, value, ev))
        self.applied: list[tuple[int, str, Any]] = []

    def apply(self, k: int) -> None:
        """Apply the events of base step ``k`` (no-op if there are none)."""
        for slave, vname, value, ev in self.by_step.get(k, ()):
            log.info("t = %s: %s = %r", format_seconds(ev.time_ns), ev.variable, value)
            try:
                slave.set(vname, value)
            except SlaveError:
                raise
            except (KeyError, ValueError, TypeError) as exc:
                raise SlaveError(slave.name, f"event {ev.variable} = {value!r} failed: {exc}", time=ev.time_ns / 1e9) from exc
            self.applied.append((ev.time_ns, ev.variable, value))


def _check_value(ev: Event, var) -> Any:
    """The event's value converted to the variable's type (cosim.conversion), or a ScenarioError."""
    if var.declared_type == "Object":  # a Python block parameter of any type
        return ev.value
    try:
        return coerce(ev.value, var.declared_type, var.item_values)
    except ConversionError as exc:
        raise ScenarioError(f"event value {ev.value!r} for {ev.variable!r} ({var.declared_type}): {exc}", ev.where) from None
