"""Scenario glue: ``serial = PORT`` in a slave table, and ``--hil SLAVE=PORT`` on the command line.

::

    [slaves.platform]
    serial = "/dev/ttyUSB0"
    like = "../../fmus/build/PitchAxis.fmu"   # the interface it replaces (units, descriptions)
    baudrate = 921600
    link_timeout = 0.5                        # seconds without a valid frame that stop the run

The device is asked for its channel list here, so connections, events, outputs and
parameters naming a channel it does not have are refused before the run, with the line.
"""

from __future__ import annotations

import logging
from collections.abc import Mapping
from typing import Any

from cosim.errors import ScenarioError
from cosim.hil.link import LinkError
from cosim.hil.slave import SerialSlave, check_references
from cosim.system import suggest

__all__ = ["open_serial_slave", "use_serial", "values_only"]

log = logging.getLogger(__name__)


def open_serial_slave(spec: Any, scenario: Any) -> SerialSlave:
    """The :class:`SerialSlave` of a ``[slaves.<name>]`` table with ``serial = ...``."""
    name, opts = spec.name, spec.serial
    where = scenario.where("slaves", name, "serial") or scenario.where("slaves", name)
    port = opts["serial"]
    if not isinstance(port, str) or not port:
        raise ScenarioError(f"serial of slave {name!r} must be a port name such as \"/dev/ttyUSB0\", got {port!r}", where)
    baudrate, timeout = opts.get("baudrate", 921600), opts.get("link_timeout", 0.5)
    if not isinstance(baudrate, int) or baudrate <= 0:
        raise ScenarioError(f"baudrate must be a positive integer, got {baudrate!r}", scenario.where("slaves", name, "baudrate"))
    if not isinstance(timeout, (int, float)) or timeout <= 0:
        raise ScenarioError(f"link_timeout must be a positive number of seconds, got {timeout!r}",
                            scenario.where("slaves", name, "link_timeout"))
    like = opts.get("like")
    if like is not None and not like.is_file():
        raise ScenarioError(f"like = {str(like)!r}: FMU not found (run `make fmus`)", scenario.where("slaves", name, "like"))
    try:
        slave = SerialSlave(name, port, like=like, baudrate=baudrate, link_timeout=float(timeout))
    except LinkError as exc:
        raise ScenarioError(f"slave {name!r}: {exc}", where) from None
    try:
        _check(slave, spec, scenario)
    except ScenarioError:
        slave.link.close()
        raise
    slave.start_values = dict(spec.parameters)
    return slave


def _check(slave: SerialSlave, spec: Any, scenario: Any) -> None:
    name = spec.name
    if slave.like_md is not None:  # the same name must mean the same quantity
        units = {v.name: v.unit or "" for v in slave.like_md.modelVariables}
        for c in slave.info.channels:
            if units.get(c.name) and c.unit and units[c.name] != c.unit:
                raise ScenarioError(f"channel {c.name!r} of the device on {slave.port} is in {c.unit!r}, "
                                    f"{slave.like.name} has it in {units[c.name]!r}", scenario.where("slaves", name, "like"))
    refs = []
    for c in scenario.connections:
        if c.source_slave == name:
            refs.append((c.source_variable, c.where, "connection from"))
        if c.target_slave == name:
            refs.append((c.target_variable, c.where, "connection to"))
    for e in scenario.events:
        sname, _, var = e.variable.partition(".")
        if sname == name:
            refs.append((var, e.where, "event on"))
    for ref in scenario.outputs or []:
        sname, _, var = ref.partition(".")
        if sname == name and not any(ch in var for ch in "*?["):
            refs.append((var, scenario.where("outputs", "variables"), "output"))
    check_references(slave, refs)
    for k in spec.parameters:
        if k not in slave.params:
            raise ScenarioError(f"the device on {slave.port} ({slave.info.device_id}) has no parameter {k!r}"
                                f"{suggest(k, list(slave.params))}; a real platform starts where it is: remove it from "
                                f"[slaves.{name}.parameters]", scenario.where("slaves", name, "parameters", k))
    step = spec.step_size or scenario.step_size or (slave.default_experiment() or {}).get("step")
    period_us = slave.info.period_us
    if step is not None and round(step * 1e6) % period_us:
        raise ScenarioError(f"step {step:g} s of slave {name!r} is not a whole multiple of the device's tick "
                            f"{period_us / 1e6:g} s", scenario.where("slaves", name) or scenario.where("experiment", "step_size"))


def use_serial(scenario: Any, ports: Mapping[str, str]) -> None:
    """Swap FMU slaves for devices (``--hil platform=/dev/ttyUSB0``): the FMU becomes ``like``.

    A device takes values only, so the derivative connections into a swapped slave (the rates its
    FMU ramped its inputs with inside a step) are dropped, each named in a warning.
    """
    for name, port in ports.items():
        spec = scenario.slaves.get(name)
        if spec is None or spec.fmu is None:
            fmus = [n for n, s in scenario.slaves.items() if s.fmu is not None]
            raise ScenarioError(f"--hil {name}={port}: the scenario has no FMU slave {name!r}{suggest(name, fmus)}")
        spec.serial, spec.fmu = {"serial": port, "like": spec.fmu}, None
        values_only(scenario, name)


def values_only(scenario: Any, name: str) -> None:
    """Drop the derivative connections into slave ``name``, each named in a warning (as a device takes them)."""
    for c in [c for c in scenario.connections if c.derivative and c.target_slave == name]:
        log.warning("--hil %s: derivative connection %s%s dropped: a device holds its inputs between ticks",
                    name, c.label, f" ({c.where})" if c.where else "")
        scenario.connections.remove(c)


def parse_hil(items: list[str]) -> dict[str, str]:
    """``["platform=/dev/ttyUSB0"]`` → ``{"platform": "/dev/ttyUSB0"}``."""
    out = {}
    for item in items:
        name, sep, port = item.partition("=")
        if not sep or not name.strip() or not port.strip():
            raise ScenarioError(f"--hil {item!r}: expected SLAVE=PORT, e.g. platform=/dev/ttyUSB0")
        out[name.strip()] = port.strip()
    return out
