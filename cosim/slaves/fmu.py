"""FMUs as slaves: the part common to Co-Simulation and Model Exchange, FMI 2.0 and 3.0.

Built on fmpy's low-level classes (``FMU2Slave``/``FMU2Model``/``FMU3Slave``/``FMU3Model``).
The hot path (getting and setting Real values) calls the FMU's C functions directly with
ctypes arrays prepared once per handle, and checks the status itself; everything else goes
through fmpy. FMU log messages are routed into :mod:`logging` (logger ``cosim.fmu.<slave>``)
and the last one is attached to a :class:`~cosim.errors.SlaveError`.
"""

from __future__ import annotations

import ctypes
import functools
import itertools
import logging
import weakref
import shutil
import tempfile
import zipfile
from xml.etree import ElementTree
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from cosim.conversion import ConversionError, coerce
from cosim.errors import ScenarioError, SlaveError
from cosim.slaves.base import Slave
from cosim.variables import Variable, normalize_type

__all__ = ["FmuSlave", "read_interface"]

log = logging.getLogger(__name__)

STATUS = ["OK", "Warning", "Discard", "Error", "Fatal", "Pending"]

# Variable type → suffix of fmpy's get/set methods (enumerations travel as integers).
_FMI2_ACCESS = {"Enumeration": "Integer"}
_FMI3_ACCESS = {"Enumeration": "Int64"}

# fmpy's FMI 2 logger proxy (it formats the printf arguments in C) keeps ONE process-wide
# pointer to the Python logger last registered. A per-slave Python callback would dangle
# once its slave is gone and crash the next FMU that logs, so every slave registers this
# one router, which never dies, and finds its slave through componentEnvironment.
_ROUTES: dict[int, weakref.ref] = {}
_next_route = itertools.count(1)


def _route2(env, instance_name, status, category, message) -> None:
    target = _ROUTES.get(env or 0)
    slave = target() if target else None
    if slave is not None:
        slave._record_log(status, category, message)
    else:
        text = (message or b"").decode("utf-8", "replace")
        log.log(logging.WARNING if status else logging.DEBUG, "FMU %s: %s",
                (instance_name or b"").decode("utf-8", "replace"), text)


_ROUTER2 = None


def _fmi2_callbacks(slave: FmuSlave):
    """Callbacks for one FMI 2 instance, logging through the process-wide router."""
    global _ROUTER2
    from fmpy import calloc, free
    from fmpy.fmi2 import (fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE, fmi2CallbackFunctions,
                           fmi2CallbackLoggerTYPE)

    if _ROUTER2 is None:
        _ROUTER2 = fmi2CallbackLoggerTYPE(_route2)
    key = next(_next_route)
    _ROUTES[key] = weakref.ref(slave)
    cb = fmi2CallbackFunctions()
    cb.logger = _ROUTER2
    cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
    cb.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
    cb.componentEnvironment = key
    try:
        from fmpy.logging import addLoggerProxy

        addLoggerProxy(ctypes.byref(cb))
    except Exception as exc:  # without the proxy, messages keep their printf placeholders
        log.debug("no fmpy logger proxy: %s", exc)
    return cb


def read_interface(path: str | Path):
    """Model description of an FMU (fmpy), with a clear error when it is missing."""
    from fmpy import read_model_description

    path = Path(path)
    if not path.is_file():
        raise ScenarioError(f"FMU not found: {path}")
    try:
        return read_model_description(str(path), validate=False)
    except Exception as exc:  # fmpy raises plain exceptions for broken archives
        raise ScenarioError(f"cannot read {path}: {exc}") from exc


def _start_value(sv) -> Any:
    s = sv.start
    if s is None:
        return None
    t = normalize_type(sv.type)
    try:
        if t == "Real":
            return float(s)
        if t == "Integer":
            return int(s)
        if t == "Boolean":
            return s if isinstance(s, bool) else str(s).lower() in ("true", "1")
    except (TypeError, ValueError):
        return s
    return s


def _variable(sv) -> Variable:
    declared = getattr(sv, "declaredType", None)
    unit = sv.unit or (getattr(declared, "unit", None) if declared is not None else None) or ""
    items = tuple((it.name, int(it.value)) for it in (getattr(declared, "items", None) or []))
    return Variable(sv.name, normalize_type(sv.type), sv.causality or "local", sv.variability or "continuous",
                    _start_value(sv), unit, sv.description or "", fmi_type=sv.type, items=items)


class FmuSlave(Slave):
    """Base of the FMU slaves; create one with :func:`cosim.slaves.factory.open_fmu`.

    Parameters
    ----------
    name : str
        Slave name.
    path : path-like
        The ``.fmu`` file.
    start_values : mapping, optional
        Parameters and start values by variable name, applied before initialization.
    tolerance : float, optional
        Relative tolerance passed to the FMU (and used by the Model Exchange solver).
    debug_logging : bool
        Ask the FMU for its debug messages.
    """

    interface = "?"
    evaluates_outputs = True

    def __init__(self, name: str, path: str | Path, *, start_values: Mapping[str, Any] | None = None,
                 tolerance: float | None = None, debug_logging: bool = False) -> None:
        super().__init__(name)
        self.path = Path(path)
        self.md = read_interface(self.path)
        self.fmi_version = int(str(self.md.fmiVersion).split(".")[0])
        if self.fmi_version not in (2, 3):
            raise ScenarioError(f"{self.path.name}: FMI {self.md.fmiVersion} is not supported (FMI 2.0 and 3.0 are)")
        self._sv = {sv.name: sv for sv in self.md.modelVariables}
        self._variables = {sv.name: _variable(sv) for sv in self.md.modelVariables}
        self.start_values = dict(start_values or {})
        self.tolerance = tolerance
        self.debug_logging = debug_logging
        self.fmu = None
        self._unzip: str | None = None
        self._initialized = False
        self._last_message = ""
        self._fmu_log = logging.getLogger(f"cosim.fmu.{name}")
        self._time = 0.0

    # --- interface --------------------------------------------------------------------------
    @property
    def variables(self) -> Mapping[str, Variable]:
        return self._variables

    def feedthrough_inputs(self) -> frozenset[str]:
        """Inputs in the ``dependencies`` of some output; an output without a
        ``dependencies`` attribute depends on every input (FMI semantics)."""
        inputs = {n for n, v in self._variables.items() if v.causality == "input"}
        deps: set[str] = set()
        for u in self.md.outputs:
            if u.dependencies is None:
                return frozenset(inputs)
            deps |= {d.name for d in u.dependencies}
        return frozenset(deps & inputs)

    def default_experiment(self) -> dict[str, float] | None:
        de = self.md.defaultExperiment
        if de is None:
            return None
        out = {}
        for key, attr in (("start", "startTime"), ("stop", "stopTime"), ("step", "stepSize"), ("tolerance", "tolerance")):
            v = getattr(de, attr, None)
            if v not in (None, ""):
                out[key] = float(v)
        return out or None

    # --- FMU plumbing -----------------------------------------------------------------------
    def _model_identifier(self, kind: str) -> str:
        iface = self.md.coSimulation if kind == "cs" else self.md.modelExchange
        if iface is None:
            raise ScenarioError(f"{self.path.name} has no {'Co-Simulation' if kind == 'cs' else 'Model Exchange'} interface")
        return iface.modelIdentifier

    def _log3(self, env, status, category, message) -> None:
        self._record_log(status, category, message)

    def _record_log(self, status: int, category: bytes | None, message: bytes | None) -> None:
        text = (message or b"").decode("utf-8", "replace")
        cat = (category or b"").decode("utf-8", "replace")
        level = logging.DEBUG if status == 0 else logging.WARNING if status == 1 else logging.ERROR
        self._fmu_log.log(level, "[%s] %s", cat, text)
        if status >= 1 or not self._last_message:
            self._last_message = text

    def _extract(self) -> str:
        from fmpy import extract

        self._unzip = tempfile.mkdtemp(prefix=f"cosim_{self.name.replace('/', '_')}_")  # SSP names nest with /
        extract(str(self.path), unzipdir=self._unzip)
        return self._unzip

    def _instantiate(self, cls, kind: str, **fmi3_options: Any) -> None:
        """Create and instantiate the fmpy object; set up fast function pointers.

        ``fmi3_options`` go to fmpy's FMI 3 ``instantiate`` (e.g. ``earlyReturnAllowed``)."""
        unzip = self._extract()
        guid = self.md.guid
        self.fmu = cls(guid=guid, unzipDirectory=unzip, modelIdentifier=self._model_identifier(kind), instanceName=self.name)
        try:
            if self.fmi_version == 2:
                cb = self._callbacks = _fmi2_callbacks(self)
                self.fmu.instantiate(callbacks=cb, loggingOn=self.debug_logging)
            else:
                self.fmu.instantiate(loggingOn=self.debug_logging, logMessage=self._log3, **fmi3_options)
        except Exception as exc:
            raise self._error(f"instantiation failed: {exc}", "instantiate") from exc
        self._c = self.fmu.component
        dll = self.fmu.dll
        if self.fmi_version == 2:
            self._get_real, self._set_real = dll.fmi2GetReal, dll.fmi2SetReal
        else:
            self._get_real, self._set_real = dll.fmi3GetFloat64, dll.fmi3SetFloat64

    def _error(self, message: str, function: str | None = None, status: int | None = None) -> SlaveError:
        return SlaveError(self.name, message, time=self._time, fmu_message=self._last_message or None,
                          function=function, status=status)

    def _call(self, function: str, *args) -> Any:
        """Call an fmpy method, converting its exceptions to SlaveError."""
        try:
            return getattr(self.fmu, function)(*args)
        except SlaveError:
            raise
        except Exception as exc:  # fmpy raises FMICallException or plain Exception
            status = getattr(exc, "status", None)
            raise self._error(f"{function} failed: {exc}", function, status) from exc

    def _accessor(self, verb: str, type_name: str) -> str:
        """fmpy method for ``verb`` ("get"/"set") of a variable type, e.g. ``setReal``, ``getInt64``."""
        return verb + (_FMI2_ACCESS if self.fmi_version == 2 else _FMI3_ACCESS).get(type_name, type_name)

    def _enter_and_exit_initialization(self, tolerance: float | None) -> None:
        """Initialization mode in and out (FMI 3 takes the experiment on entering it)."""
        if self.fmi_version == 2:
            self._call("enterInitializationMode")
        else:
            self._call("enterInitializationMode", tolerance, self._start, self._stop)
        self._call("exitInitializationMode")
        self._initialized = True

    def _apply_start_values(self) -> None:
        for name, value in self.start_values.items():
            self._set_any(name, value)

    def _set_any(self, name: str, value: Any) -> None:
        sv = self._sv.get(name)
        if sv is None:
            raise KeyError(f"{self.path.name} has no variable {name!r}")
        var = self._variables[name]
        try:
            v = coerce(value, sv.type, var.item_values)
        except ConversionError as exc:
            raise ValueError(f"{name} is {sv.type}: {exc}") from None
        self._call(self._accessor("set", sv.type), [sv.valueReference], [v])

    # --- values -----------------------------------------------------------------------------
    def get(self, name: str) -> Any:
        sv = self._sv.get(name)
        if sv is None:
            raise KeyError(f"{self.path.name} has no variable {name!r}")
        v = self._call(self._accessor("get", sv.type), [sv.valueReference])[0]
        return v.decode() if isinstance(v, bytes) and sv.type == "String" else v

    def set(self, name: str, value: Any) -> None:
        self._set_any(name, value)

    def real_handle(self, names: Sequence[str]) -> Any:
        srcs = [self._sv[n] for n in names]
        if any(sv.type not in ("Real", "Float64") for sv in srcs):
            return ("slow", tuple(names))
        n = len(srcs)
        vr = (ctypes.c_uint * n)(*[sv.valueReference for sv in srcs])
        buf = (ctypes.c_double * n)()
        return (vr, buf, n)

    def get_reals(self, handle: Any) -> Sequence[float]:
        if handle[0] == "slow":  # Float32 variables: through fmpy, one by one
            return [float(self.get(x)) for x in handle[1]]
        vr, buf, n = handle
        if self.fmi_version == 2:
            status = self._get_real(self._c, vr, n, buf)
        else:
            status = self._get_real(self._c, vr, n, buf, n)
        if status > 1:
            raise self._error(f"fmi{self.fmi_version}Get{'Real' if self.fmi_version == 2 else 'Float64'} returned {STATUS[status]}", "getReal", status)
        return buf

    def set_reals(self, handle: Any, values: Sequence[float]) -> None:
        if handle[0] == "slow":
            for x, v in zip(handle[1], values):
                self.set(x, v)
            return
        vr, buf, n = handle
        buf[:] = values
        if self.fmi_version == 2:
            status = self._set_real(self._c, vr, n, buf)
        else:
            status = self._set_real(self._c, vr, n, buf, n)
        if status > 1:
            raise self._error(f"fmi{self.fmi_version}Set{'Real' if self.fmi_version == 2 else 'Float64'} returned {STATUS[status]}", "setReal", status)

    @functools.cached_property
    def provides_directional_derivatives(self) -> bool:
        """The model description says the interface in use provides directional derivatives.

        fmpy 0.3.32 reads FMI 2's ``providesDirectionalDerivative`` but not FMI 3's
        ``providesDirectionalDerivatives``, so for FMI 3 the attribute is read from the XML.
        """
        if self.fmi_version == 2:
            iface = self.md.coSimulation if self.interface == "cs" else self.md.modelExchange
            return bool(iface is not None and iface.providesDirectionalDerivative)
        with zipfile.ZipFile(self.path) as z:
            root = ElementTree.fromstring(z.read("modelDescription.xml"))
        element = root.find("CoSimulation" if self.interface == "cs" else "ModelExchange")
        return element is not None and element.get("providesDirectionalDerivatives") in ("true", "1")

    def output_jacobian(self, outputs: Sequence[str], inputs: Sequence[str]) -> Any:
        """Columns of ``fmi2GetDirectionalDerivative`` / ``fmi3GetDirectionalDerivative`` (one
        call per input, seed 1), when the FMU provides them; else None."""
        if not self.provides_directional_derivatives:
            return None
        unknowns = [self._sv[n].valueReference for n in outputs]
        columns = []
        for name in inputs:
            columns.append(self._call("getDirectionalDerivative", unknowns, [self._sv[name].valueReference], [1.0]))
        return [list(row) for row in zip(*columns)]

    # --- life cycle -------------------------------------------------------------------------
    def terminate(self) -> None:
        fmu, self.fmu = self.fmu, None
        if fmu is not None:
            try:
                if self._initialized:
                    fmu.terminate()
            except Exception as exc:  # an FMU already in error state may refuse to terminate
                log.debug("%s: terminate: %s", self.name, exc)
            try:
                fmu.freeInstance()
            except Exception as exc:
                log.debug("%s: freeInstance: %s", self.name, exc)
        if self._unzip:
            shutil.rmtree(self._unzip, ignore_errors=True)
            self._unzip = None
        self._initialized = False
