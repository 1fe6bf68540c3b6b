"""Creating slaves: the one place that knows every kind.

A scenario's ``[slaves.<name>]`` table names its kind by one key — ``fmu``, ``block``, ``serial``
(a device on a serial port, :mod:`cosim.hil`) or (in Python) ``instance`` — and
:func:`make_slave` turns it into a :class:`~cosim.slaves.base.Slave`. Adding a kind means adding
its key to ``KINDS`` and one ``_make_<kind>`` function here. FMUs are opened by :func:`open_fmu`,
which chooses the Co-Simulation or the Model Exchange slave.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

from cosim.conversion import ConversionError, coerce
from cosim.errors import ScenarioError
from cosim.slaves.base import Slave
from cosim.slaves.fmu import FmuSlave, read_interface
from cosim.slaves.fmu_cs import CoSimulationSlave
from cosim.slaves.fmu_me import ModelExchangeSlave
from cosim.slaves.python_block import BlockSlave, load_block_class
from cosim.system import suggest

__all__ = ["KINDS", "make_slave", "open_fmu"]

#: The keys that name a slave's kind in a scenario, in the order they are looked for.
KINDS = ("fmu", "block", "instance", "serial")

Where = Callable[..., "str | None"]


def open_fmu(name: str, path: str | Path, interface: str | None = None, **kwargs: Any) -> FmuSlave:
    """Create the slave for an FMU.

    Parameters
    ----------
    name : str
        Slave name.
    path : path-like
        The ``.fmu`` file.
    interface : {"cs", "me", None}
        Co-Simulation or Model Exchange; None prefers Co-Simulation.
    **kwargs
        Passed to :class:`~cosim.slaves.fmu_cs.CoSimulationSlave` or
        :class:`~cosim.slaves.fmu_me.ModelExchangeSlave` (``solver`` only to the latter).
    """
    md = read_interface(path)
    if interface is None:
        interface = "cs" if md.coSimulation is not None else "me"
    interface = interface.lower()
    if interface in ("cs", "cosimulation", "co-simulation"):
        return CoSimulationSlave(name, path, **{k: v for k, v in kwargs.items() if k != "solver"})
    if interface in ("me", "modelexchange", "model-exchange"):
        return ModelExchangeSlave(name, path, **kwargs)
    raise ScenarioError(f"interface must be 'cs' or 'me', got {interface!r}")


def make_slave(spec: Any, where: Where, scenario: Any = None) -> Slave:
    """The slave of one ``[slaves.<name>]`` table (a :class:`cosim.scenario.SlaveSpec`).

    ``where(*key_path, value=None)`` gives the ``file:line`` of a key for error messages. A serial
    device also needs its ``scenario``: its channels are checked against the connections, events
    and outputs before the run.
    """
    if spec.serial is not None:
        from cosim.hil.scenario import open_serial_slave

        return open_serial_slave(spec, scenario)
    if spec.instance is not None:
        return _make_instance(spec, where)
    if spec.block is not None:
        return _make_block(spec, where)
    return _make_fmu(spec, where)


def _make_instance(spec: Any, where: Where) -> Slave:
    if not isinstance(spec.instance, Slave):
        raise ScenarioError(f"slaves.{spec.name}.instance must be a cosim Slave", where("slaves", spec.name))
    spec.instance.name = spec.name
    return spec.instance


def _make_block(spec: Any, where: Where) -> Slave:
    try:
        cls = load_block_class(spec.block)
    except ScenarioError as exc:
        raise ScenarioError(exc.reason, where("slaves", spec.name, "block", value=spec.block)) from None
    ctor = {k: v for k, v in spec.parameters.items() if k in cls.parameters}
    for k in spec.parameters:
        if k not in cls.parameters and k not in cls.inputs:
            raise ScenarioError(f"block {spec.block} has no parameter or input {k!r}"
                                f"{suggest(k, [*cls.parameters, *cls.inputs])}", where("slaves", spec.name, "parameters", k))
    slave = BlockSlave(spec.name, cls, ctor)
    for k, v in spec.parameters.items():
        if k in cls.inputs and k not in cls.parameters:
            slave.block.set(k, v)
    return slave


def _missing_fmu(spec: Any, where: str | None) -> ScenarioError:
    p = spec.fmu
    hint = (f"build it with `.venv/bin/python -m fmus build MODEL.mo --model {p.stem} --out {p.parent}`"
            f" (or `from fmus import build; build([...], '{p.stem}', '{p.parent}')`)")
    if "fmus/build" in p.as_posix() or p.parent.name == "build":
        hint = f"run `make fmus` (it builds the models listed in fmus/exports.toml into fmus/build), or {hint}"
    return ScenarioError(f"FMU of slave {spec.name!r} not found: {p}; {hint}", where)


def _make_fmu(spec: Any, where: Where) -> Slave:
    if not spec.fmu.is_file():
        raise _missing_fmu(spec, where("slaves", spec.name, "fmu"))
    if spec.interface not in (None, "cs", "me"):
        raise ScenarioError(f"interface must be 'cs' or 'me', got {spec.interface!r}", where("slaves", spec.name, "interface"))
    try:
        slave = open_fmu(spec.name, spec.fmu, spec.interface, tolerance=spec.tolerance, debug_logging=spec.debug_logging,
                         **({"solver": spec.solver} if spec.solver else {}))
    except ScenarioError as exc:
        raise ScenarioError(exc.reason, where("slaves", spec.name)) from None
    for k in spec.parameters:
        var = slave.variables.get(k)
        pw = where("slaves", spec.name, "parameters", k)
        if var is None:
            settable = [n for n, x in slave.variables.items() if x.is_parameter or x.causality == "input" or x.start is not None]
            raise ScenarioError(f"{spec.fmu.name} has no variable {k!r}{suggest(k, settable)}", pw)
        if var.causality in ("output", "independent") or (var.start is None and not var.is_parameter and var.causality != "input"):
            raise ScenarioError(f"{k!r} of {spec.fmu.name} is {var.causality} without a start value; it cannot be set", pw)
        if var.variability == "constant":
            raise ScenarioError(f"{k!r} of {spec.fmu.name} is a constant", pw)
        try:
            spec.parameters[k] = coerce(spec.parameters[k], var.declared_type, var.item_values)
        except ConversionError as exc:
            raise ScenarioError(f"{k!r} of {spec.fmu.name} is {var.declared_type}: {exc}", pw) from None
    slave.start_values = dict(spec.parameters)
    return slave
