"""The HIL adapter: a device on a serial port as a co-simulation slave.

Its variables are the device's channels (telemetry → outputs, commands → inputs,
parameters), described with the units and descriptions of the FMU it replaces
(``like``), plus ``link_late``. Each step it sends one COMMAND with every input and waits
for the TELEMETRY of the step's end time, so the run is paced by the device's clock. The
device applies a command at its next tick: the platform's inputs act one device period
late, which :class:`cosim.hil.delay.DelayedInputs` reproduces in simulation.

A TELEMETRY frame missing at its deadline (half a step after its device time) leaves the
outputs at their last values and sets ``link_late`` to 1 for that step. No valid frame for
``link_timeout`` seconds: the adapter commands zero, disarms and raises
:class:`~cosim.errors.SlaveError` with the port, the time and the last frame received; the
execution keeps the results recorded up to then.
"""

from __future__ import annotations

import logging
import time
from collections import OrderedDict, deque
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from cosim.errors import ScenarioError, SlaveError
from cosim.hil.link import Link, LinkError
from cosim.hil.protocol import (Direction, ErrorCode, Kind, MsgType, Status, decode_telemetry, encode_command,
                                encode_set_param)
from cosim.slaves.base import Slave
from cosim.system import suggest
from cosim.variables import Variable

__all__ = ["SerialSlave", "LATE_FLAG"]

log = logging.getLogger(__name__)

#: Output set to 1 on a step whose telemetry was late (values held), else 0.
LATE_FLAG = "link_late"
_US = 1_000
_MAX_PENDING = 1024


class SerialSlave(Slave):
    """A serial-attached device speaking ``docs/hil-protocol.md``.

    Parameters
    ----------
    name : str
        Slave name in the scenario.
    port : str
        Serial device (``/dev/ttyUSB0``; a pty for the emulator).
    like : path, optional
        The FMU the device replaces: units, descriptions and default experiment.
    baudrate : int
    link_timeout : float
        Seconds without a valid frame after which the run stops.
    start_values : mapping, optional
        Device parameters to set before streaming (refused by the device → error).

    Notes
    -----
    The port is opened and the handshake done here, so a scenario that connects a
    channel the device does not have is refused before anything runs.
    """

    def __init__(self, name: str, port: str, *, like: str | Path | None = None, baudrate: int = 921600,
                 link_timeout: float = 0.5, start_values: Mapping[str, Any] | None = None) -> None:
        super().__init__(name)
        self.port, self.like, self.link_timeout = port, Path(like) if like else None, float(link_timeout)
        self.start_values = dict(start_values or {})
        self.link = Link(port, baudrate)
        try:
            self.info = self.link.handshake()
        except LinkError:
            self.link.close()
            raise
        self.outs = self.info.of(Direction.OUT)
        self.ins = self.info.of(Direction.IN)
        self.params = {c.name: c for c in self.info.of(Direction.PARAM)}
        self.like_md = _model_description(self.like) if self.like else None
        described = {v.name: v for v in self.like_md.modelVariables} if self.like_md else {}
        v: dict[str, Variable] = {}
        for c, causality in [*((c, "output") for c in self.outs), *((c, "input") for c in self.ins),
                             *((c, "parameter") for c in self.params.values())]:
            sv = described.get(c.name)
            start = None if causality == "output" else _float(sv.start) if sv is not None else 0.0
            v[c.name] = Variable(c.name, "Real", causality, "continuous" if causality != "parameter" else "fixed",
                                 start, c.unit, (sv.description or "") if sv is not None else Kind.NAMES[c.kind])
        v[LATE_FLAG] = Variable(LATE_FLAG, "Real", "output", "discrete", 0.0, "1",
                                "1 when this step's telemetry was late and the outputs hold their last values")
        self._variables = v
        self._out_index = {c.name: i for i, c in enumerate(self.outs)}
        self._in_index = {c.name: i for i, c in enumerate(self.ins)}
        self._reset_run_state()

    def _reset_run_state(self) -> None:
        self.inputs = [self._variables[c.name].start or 0.0 for c in self.ins]
        self.outputs = [0.0] * len(self.outs)
        self.late = 0.0
        self.late_frames = self.late_commands = self.stale_frames = 0
        self.latencies: list[float] = []
        self._pending: OrderedDict[int, float] = OrderedDict()
        self._cmd_seq = -1
        self._t_unwrap = 0
        self._last_t_raw: int | None = None
        self._t_dev = -1
        self._queue: deque = deque()
        self._offset: float | None = None
        self._offset_at = 0.0
        self.status = 0
        self._time = 0.0
        self._streaming = False

    # --- interface --------------------------------------------------------------------------
    @property
    def variables(self) -> Mapping[str, Variable]:
        return self._variables

    def feedthrough_inputs(self) -> frozenset[str]:
        """None: a command acts from the device's next tick on, never on this step's outputs."""
        return frozenset()

    def default_experiment(self) -> dict[str, float] | None:
        de = self.like_md.defaultExperiment if self.like_md else None
        if de is None:
            return {"step": self.info.period_us / 1e6}
        return {k: float(getattr(de, a)) for k, a in (("start", "startTime"), ("stop", "stopTime"), ("step", "stepSize"))
                if getattr(de, a, None) not in (None, "")}

    # --- life cycle -------------------------------------------------------------------------
    def setup(self, start_ns: int, stop_ns: int, seed: int) -> None:
        self._reset_run_state()
        self._start_ns = start_ns
        self._time = start_ns / 1e9
        for name, value in self.start_values.items():
            if name not in self.params:
                raise self._error(f"the device has no parameter {name!r}{suggest(name, list(self.params))}")
            code = self._request(MsgType.SET_PARAM, encode_set_param(self.params[name].index, float(value)))
            if code != ErrorCode.OK:
                raise self._error(f"the device refused parameter {name} = {value}: {ErrorCode.NAMES.get(code, code)}")

    def initialize(self) -> None:
        for msg, payload, what in ((MsgType.MODE, b"\x01", "start streaming"), (MsgType.ARM, b"\x01", "arm")):
            code = self._request(msg, payload)
            if code != ErrorCode.OK:
                raise self._error(f"the device refused to {what}: {ErrorCode.NAMES.get(code, code)}"
                                  + (f" ({self.link.last_error})" if self.link.last_error else ""))
        self._streaming = True
        self._wait_for(0, time.monotonic() + self.link_timeout)
        if self._t_dev < 0:
            self._fail("no telemetry after starting the stream")

    def do_step(self, t_ns: int, dt_ns: int) -> bool:
        self._time = t_ns / 1e9
        seq, sent = self._send(MsgType.COMMAND, encode_command(self.inputs))
        self._pending[seq] = sent
        if len(self._pending) > _MAX_PENDING:  # a device that never acknowledges: keep memory bounded
            self._pending.popitem(last=False)
        target_us = (t_ns + dt_ns - self._start_ns) // _US
        deadline = self._offset + target_us / 1e6 + 0.5 * dt_ns / 1e9
        got = self._wait_for(target_us, deadline)
        self.late = 0.0 if got else 1.0
        if not got:
            self.late_frames += 1
        elif self._cmd_seq != seq:  # the device's tick came before this step's command
            self.late_commands += 1
        if self.status & Status.FAULT:
            self._fail(f"the device reports a plant fault ({self.link.last_error or 'no message'})")
        if self.status & Status.WATCHDOG:
            self._fail("the device's watchdog switched the actuators off")
        return True

    def terminate(self) -> None:
        link = self.link
        if link.closed:
            return
        if self._streaming:
            self._safe_stop()
        link.close()

    # --- values -----------------------------------------------------------------------------
    def get(self, name: str) -> Any:
        if name in self._out_index:
            return self.outputs[self._out_index[name]]
        if name in self._in_index:
            return self.inputs[self._in_index[name]]
        if name == LATE_FLAG:
            return self.late
        if name in self.params:
            return float(self.start_values.get(name, self._variables[name].start or 0.0))
        raise KeyError(f"device on {self.port} has no channel {name!r}")

    def set(self, name: str, value: Any) -> None:
        if name in self._in_index:
            self.inputs[self._in_index[name]] = float(value)
        elif name in self.params:
            if self._streaming:
                raise SlaveError(self.name, f"parameter {name} cannot change while the device streams", time=self._time)
            self.start_values[name] = float(value)
        else:
            raise KeyError(f"device on {self.port} has no command channel {name!r}")

    def real_handle(self, names: Sequence[str]) -> Any:
        return tuple(names)

    def get_reals(self, handle: Any) -> list[float]:
        return [self.get(n) for n in handle]

    def set_reals(self, handle: Any, values: Sequence[float]) -> None:
        idx = self._in_index
        for n, x in zip(handle, values):
            self.inputs[idx[n]] = float(x)

    # --- statistics -------------------------------------------------------------------------
    def statistics(self) -> dict[str, Any]:
        """Link counters and the round-trip latency (command sent → first telemetry applying it)."""
        c = self.link.counters
        lat = np.asarray(self.latencies) * 1e3
        pct = {f"latency_p{p}_ms": float(np.percentile(lat, p)) if lat.size else float("nan") for p in (50, 90, 99)}
        return {"port": self.port, "device": self.info.device_id, "device_period_s": self.info.period_us / 1e6,
                "frames": c.frames, "corrupt_frames": self.link.reader.corrupt, "dropped_frames": c.dropped,
                "duplicated_frames": c.duplicated, "late_frames": self.late_frames, "late_commands": self.late_commands,
                "stale_frames": self.stale_frames,
                "device_errors": c.device_errors, "skipped_bytes": self.link.reader.skipped_bytes, **pct,
                "latency_max_ms": float(lat.max()) if lat.size else float("nan"), "latency_samples": int(lat.size)}

    # --- internals --------------------------------------------------------------------------
    def _wait_for(self, target_us: int, deadline: float) -> bool:
        """Take the telemetry of device time ``target_us`` (± half a tick), reading until ``deadline``.

        When the host is behind, newer frames wait in the queue, so every step gets the
        sample of its own time. A target frame that was lost (a newer one is already there)
        is late at once: the outputs hold, the newer frame waits for its own step.
        """
        half = self.info.period_us // 2
        while True:
            q = self._queue
            while q and q[0][0] < target_us - half:
                q.popleft()
            if q and q[0][0] > target_us + half:
                return False
            if q:
                t, tel = q.popleft()
                self._t_dev, self.outputs, self.status, self._cmd_seq = t, list(tel.values), tel.status, tel.cmd_seq
                return True
            try:
                frames = self.link.receive(deadline)
            except LinkError as exc:
                self._fail(exc.reason, closed=True)
            for f in frames:
                if f.type == MsgType.TELEMETRY:
                    self._telemetry(f)
            now = time.monotonic()
            if not self._queue:
                if now - self.link.last_rx_time > self.link_timeout:
                    self._fail(f"no valid frame for {self.link_timeout:g} s (link timeout)")
                if now >= deadline:
                    return False

    def _telemetry(self, f) -> None:
        """Queue a TELEMETRY frame; measure the latency of the command it acknowledges."""
        now = time.monotonic()
        try:
            tel = decode_telemetry(f, len(self.outs))
        except ValueError as exc:
            log.warning("%s: ignoring %s", self.port, exc)
            return
        if self._last_t_raw is not None and tel.t_us < self._last_t_raw - (1 << 31):
            self._t_unwrap += 1 << 32  # the u32 microsecond clock wraps every 71.6 min
        self._last_t_raw = tel.t_us
        t = tel.t_us + self._t_unwrap
        if self._queue and t <= self._queue[-1][0] or t <= self._t_dev:
            self.stale_frames += 1  # out of order or repeated device time
            return
        self._queue.append((t, tel))
        # offset = wall time of device time 0; the minimum transit, allowed to drift 100 ppm
        off = now - t / 1e6
        if self._offset is None or off < self._offset + 1e-4 * (now - self._offset_at):
            self._offset, self._offset_at = off, now
        pend = self._pending
        if tel.cmd_seq in pend:
            while pend:
                s, sent = pend.popitem(last=False)
                if s == tel.cmd_seq:
                    self.latencies.append(now - sent)
                    break

    def _request(self, msg: int, payload: bytes) -> int:
        try:
            return self.link.request(msg, payload, timeout=max(1.0, self.link_timeout), keep=self._keep)
        except LinkError as exc:
            self._fail(exc.reason, closed=self.link.closed)

    def _keep(self, f) -> None:
        if f.type == MsgType.TELEMETRY:
            self._telemetry(f)

    def _send(self, msg: int, payload: bytes) -> tuple[int, float]:
        try:
            return self.link.send(msg, payload)
        except LinkError as exc:
            self._fail(exc.reason, closed=True)

    def _safe_stop(self) -> None:
        """Zero the actuators, disarm, stop streaming; best effort on a failing link."""
        zero = [0.0 if c.kind == Kind.ACTUATOR else x for c, x in zip(self.ins, self.inputs)]
        try:
            self.link.send(MsgType.COMMAND, encode_command(zero))
            self.link.send(MsgType.ARM, b"\x00")
            self.link.send(MsgType.MODE, b"\x00")
        except LinkError as exc:
            log.warning("%s: could not stop the device cleanly: %s", self.port, exc)
        self._streaming = False

    def _error(self, message: str) -> SlaveError:
        last = self.link.last_text or "nothing"
        return SlaveError(self.name, f"{message} [port {self.port}; last received: {last}]", time=self._time)

    def _fail(self, message: str, closed: bool = False) -> None:
        if not closed and self._streaming:
            self._safe_stop()
        raise self._error(message)


def _model_description(path: Path):
    from fmpy import read_model_description

    if not path.is_file():
        raise ScenarioError(f"like = {str(path)!r}: FMU not found (run `make fmus`)")
    return read_model_description(str(path), validate=False)


def _float(x: Any) -> float:
    try:
        return float(x)
    except (TypeError, ValueError):
        return 0.0


def check_references(slave: SerialSlave, refs: Sequence[tuple[str, str | None, str]]) -> None:
    """Refuse, before the run, every ``(variable, where, role)`` the device has no channel for."""
    for var, where, role in refs:
        if var in slave.variables:
            continue
        pool = [n for n in slave.variables if n != LATE_FLAG]
        like = ""
        if slave.like_md is not None and any(v.name == var for v in slave.like_md.modelVariables):
            like = f" ({slave.like.name} has it; the device does not)"
        raise ScenarioError(f"{role} {slave.name}.{var}: the device on {slave.port} ({slave.info.device_id}) has no "
                            f"channel {var!r}{like}{suggest(var, pool)}", where)
