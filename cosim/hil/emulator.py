"""Firmware emulator: an FMU in real time behind the HIL protocol, on a pty or a serial port.

::

    python -m cosim.hil.emulator --fmu fmus/build/PitchAxis.fmu --pty [--rate 1000] [--baudrate 921600]
        [--actuator u=-24:24] [--watchdog 100] [--log applied.csv] [--noise 'n_*']
    python -m cosim.hil.emulator --fmu ... --port /dev/ttyUSB1 --baudrate 921600

The first line on stdout is ``device: /dev/pts/N`` (the port to give the host). The
emulator behaves like the platform's firmware: a fixed-rate tick at which it samples the
sensors, applies the newest command (actuators clamped to their limits and zero unless
armed) and sends one TELEMETRY frame; between ticks it decodes what arrives byte by byte
(:mod:`cosim.hil.firmware`). Its channel list is the FMU's outputs (sensors), inputs
(actuators and environment: base motion and noise, which the master drives) and Real
parameters. When armed and no COMMAND or HEARTBEAT arrives for the watchdog time, it
switches the actuators off, disarms and reports the watchdog until armed again.
"""

from __future__ import annotations

import argparse
import csv
import fnmatch
import logging
import math
import os
import select
import signal
import sys
import time
import tty
from collections import deque
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from cosim.hil.firmware import ByteDecoder, frame, pack, unpack
from cosim.hil.plant import FmuPlant

__all__ = ["Emulator", "main"]

log = logging.getLogger(__name__)

# message types, status bits and codes as numbered in docs/hil-protocol.md
HELLO, INFO, CHANNEL, ACK, HEARTBEAT = 0x01, 0x02, 0x03, 0x05, 0x06
SET_PARAM, MODE, ARM, COMMAND, TELEMETRY, ERROR = 0x10, 0x11, 0x12, 0x13, 0x20, 0x7F
ARMED, STREAMING, WATCHDOG, CLAMPED, STALE, RX_ERROR, FAULT = 1, 2, 4, 8, 16, 32, 64
E_OK, E_UNKNOWN_TYPE, E_BAD_LENGTH, E_BAD_INDEX, E_NOT_ALLOWED, E_VERSION, E_PLANT, E_WATCHDOG = 0, 2, 3, 4, 5, 6, 7, 8
OUT, IN, PARAM = 0, 1, 2
SENSOR, ACTUATOR, ENVIRONMENT = 0, 1, 2
PROTOCOL_VERSION = 1
IDLE_HEARTBEAT_S = 0.1
TX_QUEUE_FRAMES = 256  # transmit buffer of the emulated line: holds the handshake (INFO + a CHANNEL per variable)


@dataclass
class _Var:
    name: str
    vr: int
    unit: str
    kind: int
    lo: float
    hi: float
    value: float


class Emulator:
    """The device: channel list from the FMU, a real-time tick, the protocol's state machine.

    Parameters
    ----------
    fmu : path
        Co-Simulation FMU of the platform.
    fd : int
        File descriptor of the link (pty master or an open serial port).
    rate : float
        Tick (telemetry) rate in Hz; default the FMU's default experiment step.
    actuators : dict
        ``{input: (lo, hi)}``: the motor commands, clamped and switched off by the watchdog.
    watchdog_ms : int
        Actuators off when armed and nothing arrived for this long.
    device_id : str
    log_path : path, optional
        CSV of the inputs applied at every tick (time, then one column per input).
    noise : str, optional
        Glob of environment inputs (``"n_*"``) that get seeded unit white noise at each tick
        while no COMMAND has arrived in the session: a recording (``cosim.hil record``)
        then sees sensor noise as on the real bench, where no master drives it.
    seed : int
        Seed of that noise.
    wire_baud : int, optional
        On a pty, emulate the transmission time of a serial line at this baud rate (8N1)
        in both directions; a pty otherwise delivers at once.
    """

    def __init__(self, fmu: Path, fd: int, *, rate: float | None = None, actuators: dict | None = None,
                 watchdog_ms: int = 100, device_id: str | None = None, log_path: Path | None = None,
                 noise: str | None = None, seed: int = 0, wire_baud: int | None = None) -> None:
        self.plant = FmuPlant(Path(fmu))
        md = self.plant.md
        step = md.defaultExperiment.stepSize if md.defaultExperiment and md.defaultExperiment.stepSize else 1e-3
        self.period_us = round(1e6 / rate) if rate else round(float(step) * 1e6)
        self.fd = fd
        self.watchdog_s = watchdog_ms / 1e3
        self.watchdog_ms = watchdog_ms
        self.device_id = device_id or f"emulator:{Path(fmu).name}"
        actuators = dict(actuators or {})
        real = [v for v in md.modelVariables if v.type in ("Real", "Float64")]
        unknown = set(actuators) - {v.name for v in real if v.causality == "input"}
        if unknown:
            raise ValueError(f"--actuator {sorted(unknown)[0]!r}: {Path(fmu).name} has no such Real input")

        def limits(v, name):
            if name in actuators:
                return actuators[name]
            lo = float(v.min) if v.min not in (None, "") else -math.inf
            hi = float(v.max) if v.max not in (None, "") else math.inf
            return lo, hi

        def start(v):
            return float(v.start) if v.start not in (None, "") else 0.0

        self.outputs = [_Var(v.name, v.valueReference, v.unit or "", SENSOR, -math.inf, math.inf, 0.0)
                        for v in real if v.causality == "output"]
        self.inputs = [_Var(v.name, v.valueReference, v.unit or "", ACTUATOR if v.name in actuators else ENVIRONMENT,
                            *limits(v, v.name), start(v)) for v in real if v.causality == "input"]
        self.params = [_Var(v.name, v.valueReference, v.unit or "", SENSOR, *limits(v, v.name), start(v))
                       for v in real if v.causality == "parameter" and v.variability != "constant"]
        self.decoder = ByteDecoder()
        self.seq = 0
        self.streaming = self.armed = self.watchdog_tripped = self.faulted = False
        self.set_params: dict[int, float] = {}
        self.command: list[float] = [x.value for x in self.inputs]
        self.cmd_seq = 0xFFFF
        self.new_command = self.clamped = False
        self.rx_errors_reported = 0
        self.last_rx = time.monotonic()
        self.tick_n = 0
        self.overruns = 0
        self.tx_dropped = 0
        # emulated line (a pty has no baud rate): 10 bits per byte at wire_baud, each direction
        self.wire_s_per_byte = 10.0 / wire_baud if wire_baud else 0.0
        self._tx: deque = deque()
        self._rx: deque = deque()
        self._tx_free = self._rx_free = 0.0
        os.set_blocking(fd, False)
        self.log_path = log_path
        self._noisy = [i for i, v in enumerate(self.inputs) if noise and v.kind == ENVIRONMENT and fnmatch.fnmatchcase(v.name, noise)]
        self._rng = np.random.default_rng(seed)
        self._commanded = False
        self._log_rows: list[list[float]] = []

    # --- output -----------------------------------------------------------------------------
    def send(self, msg_type: int, payload: bytes = b"") -> None:
        data = frame(msg_type, self.seq, payload)
        self.seq = (self.seq + 1) & 0xFFFF
        if self.wire_s_per_byte:  # the frame leaves when the line has carried it
            if len(self._tx) >= TX_QUEUE_FRAMES:  # the line is slower than the data: the buffer overflows
                self.tx_dropped += 1
                return
            start = max(time.monotonic(), self._tx_free)
            self._tx_free = start + len(data) * self.wire_s_per_byte
            self._tx.append((self._tx_free, data))
        else:
            self._write(data)

    def _write(self, data: bytes) -> None:
        try:  # a full transmit buffer (nobody reading) drops the frame, as a UART driver would
            os.write(self.fd, data)
        except BlockingIOError:
            self.tx_dropped += 1

    def _receive(self, data: bytes, now: float) -> None:
        """Decode; with an emulated wire, a frame is handled once the line has carried it."""
        for msg_type, seq, payload in self.decoder.feed(data):
            if self.wire_s_per_byte:
                self._rx_free = max(now, self._rx_free) + (len(payload) + 8) * self.wire_s_per_byte
                self._rx.append((self._rx_free, msg_type, seq, payload))
            else:
                self.handle(msg_type, seq, payload, now)

    def _flush_wire(self, now: float) -> float:
        """Deliver what the emulated line has carried by ``now``; returns when the next item is due."""
        while self._tx and self._tx[0][0] <= now:
            self._write(self._tx.popleft()[1])
        while self._rx and self._rx[0][0] <= now:
            t, msg_type, seq, payload = self._rx.popleft()
            self.handle(msg_type, seq, payload, t)
        return min([q[0][0] for q in (self._tx, self._rx) if q], default=math.inf)

    def ack(self, msg_type: int, seq: int, code: int = E_OK) -> None:
        self.send(ACK, pack("BHB", msg_type, seq, code))

    def error(self, code: int, seq: int, text: str) -> None:
        self.send(ERROR, pack("BH", code, seq) + text.encode()[:200])

    def _status(self) -> int:
        s = (ARMED if self.armed else 0) | (STREAMING if self.streaming else 0)
        s |= (WATCHDOG if self.watchdog_tripped else 0) | (FAULT if self.faulted else 0)
        s |= CLAMPED if self.clamped else 0
        s |= RX_ERROR if self.decoder.errors > self.rx_errors_reported else 0
        return s

    # --- input ------------------------------------------------------------------------------
    def handle(self, msg_type: int, seq: int, p: bytes, now: float) -> None:
        if msg_type == HELLO:
            if len(p) != 1 or p[0] != PROTOCOL_VERSION:
                self.error(E_VERSION, seq, f"protocol version {PROTOCOL_VERSION} only")
                return
            self._send_info()
        elif msg_type == COMMAND:
            if not self.streaming:
                self.error(E_NOT_ALLOWED, seq, "COMMAND while idle")
            elif len(p) != 4 * len(self.inputs):
                self.error(E_BAD_LENGTH, seq, f"COMMAND needs {4 * len(self.inputs)} bytes, got {len(p)}")
            else:
                self.last_rx = now
                values = unpack(f"{len(self.inputs)}f", p)
                for i, (var, x) in enumerate(zip(self.inputs, values)):
                    y = min(max(x, var.lo), var.hi) if not math.isnan(x) else 0.0
                    self.clamped |= y != x
                    self.command[i] = y
                self.cmd_seq, self.new_command, self._commanded = seq, True, True
        elif msg_type == HEARTBEAT:
            self.last_rx = now
        elif msg_type == ARM:
            if len(p) != 1:
                self.ack(msg_type, seq, E_BAD_LENGTH)
                return
            self.armed = bool(p[0])
            self.watchdog_tripped = False
            self.last_rx = now
            self.ack(msg_type, seq)
        elif msg_type == MODE:
            if len(p) != 1 or p[0] not in (0, 1):
                self.ack(msg_type, seq, E_BAD_LENGTH)
            elif p[0] == 1:
                self._start_session(seq, now)
            else:
                self._stop_session()
                self.ack(msg_type, seq)
        elif msg_type == SET_PARAM:
            if len(p) != 10:
                self.ack(msg_type, seq, E_BAD_LENGTH)
                return
            index, value = unpack("Hd", p)
            if self.streaming:
                self.ack(msg_type, seq, E_NOT_ALLOWED)
            elif index >= len(self.params):
                self.ack(msg_type, seq, E_BAD_INDEX)
            else:
                self.set_params[index] = value
                self.ack(msg_type, seq)
        else:
            self.error(E_UNKNOWN_TYPE, seq, f"unknown message type 0x{msg_type:02x}")

    def _send_info(self) -> None:
        n = len(self.outputs) + len(self.inputs) + len(self.params)
        self.send(INFO, pack("BHIH", PROTOCOL_VERSION, n, self.period_us, self.watchdog_ms) + self.device_id.encode()[:200])
        for direction, group in ((OUT, self.outputs), (IN, self.inputs), (PARAM, self.params)):
            for i, v in enumerate(group):
                name = v.name.encode()
                self.send(CHANNEL, pack("HBBffB", i, direction, v.kind, _f32(v.lo), _f32(v.hi), len(name)) + name + v.unit.encode())

    def _start_session(self, seq: int, now: float) -> None:
        self._stop_session()
        params = {self.params[i].vr: v for i, v in self.set_params.items()}
        self.command = [x.value for x in self.inputs]
        self.cmd_seq, self.new_command, self._commanded = 0xFFFF, False, False
        try:
            self.plant.start(params, {x.vr: x.value for x in self.inputs})
        except Exception as exc:  # the plant's failure is the device's error, reported on the link
            self.ack(MODE, seq, E_PLANT)
            self.error(E_PLANT, seq, f"plant failed to start: {exc}")
            return
        self.ack(MODE, seq)
        self.streaming, self.faulted = True, False
        self.tick_n = 0
        self.t0 = now
        self.last_rx = now

    def _stop_session(self) -> None:
        if self.streaming:
            self.plant.stop()
            self.write_log()
        self.streaming = self.armed = False

    # --- the tick ---------------------------------------------------------------------------
    def tick(self, now: float) -> None:
        """Sample the sensors, apply the newest command, send telemetry, advance the plant one period."""
        if self.armed and now - self.last_rx > self.watchdog_s:
            self.armed, self.watchdog_tripped = False, True
            self.error(E_WATCHDOG, self.cmd_seq, f"no command for {1e3 * (now - self.last_rx):.0f} ms: actuators off")
        if self._noisy and not self._commanded:
            for i, x in zip(self._noisy, self._rng.standard_normal(len(self._noisy))):
                self.command[i] = float(np.float32(x))
        applied = [x if (var.kind != ACTUATOR or self.armed) else 0.0 for var, x in zip(self.inputs, self.command)]
        t = self.tick_n * self.period_us
        status = self._status() | (0 if self.new_command else STALE)
        self.rx_errors_reported = self.decoder.errors
        self.clamped = self.new_command = False
        if not self.faulted:
            try:
                values = self.plant.get([v.vr for v in self.outputs])  # sample, then actuate
                self.plant.set_inputs([v.vr for v in self.inputs], applied)
            except Exception as exc:
                self._fault(exc)
        if self.faulted:
            status |= FAULT
            values = [math.nan] * len(self.outputs)
        self.send(TELEMETRY, pack(f"IHH{len(values)}f", t & 0xFFFFFFFF, self.cmd_seq, status, *values))
        if self.log_path is not None:
            self._log_rows.append([t / 1e6, self.cmd_seq, *applied])
        if not self.faulted:
            try:
                self.plant.step(self.tick_n, self.period_us / 1e6)
            except Exception as exc:
                self._fault(exc)
        self.tick_n += 1

    def _fault(self, exc: Exception) -> None:
        self.faulted = True
        self.armed = False
        self.error(E_PLANT, self.cmd_seq, f"plant failed at t = {self.plant.t:.6f} s: {exc}")

    def write_log(self) -> None:
        if self.log_path is None or not self._log_rows:
            return
        tmp = self.log_path.with_name(self.log_path.name + ".part")
        with open(tmp, "w", newline="") as f:
            w = csv.writer(f)
            w.writerow(["time", "cmd_seq", *[v.name for v in self.inputs]])
            w.writerows(self._log_rows)
        tmp.replace(self.log_path)  # whole or not at all: a reader never sees half a log
        self._log_rows = []

    # --- main loop --------------------------------------------------------------------------
    def run(self, stop: float | None = None) -> None:
        """Serve until the link closes (or ``stop`` seconds have passed)."""
        period = self.period_us / 1e6
        next_idle = time.monotonic()
        end = time.monotonic() + stop if stop else math.inf
        while time.monotonic() < end:
            now = time.monotonic()
            wire_due = self._flush_wire(now) if self.wire_s_per_byte else math.inf
            if self.streaming:
                due = self.t0 + self.tick_n * period
                if now >= due:
                    if now - due > period:
                        self.overruns += 1
                    self.tick(now)
                    continue
                wait = due - now
            else:
                if now >= next_idle:
                    self.send(HEARTBEAT, pack("H", self._status()))
                    next_idle = now + IDLE_HEARTBEAT_S
                wait = next_idle - now
            ready, _, _ = select.select([self.fd], [], [], max(0.0, min(wait, wire_due - now)))
            if ready:
                try:
                    data = os.read(self.fd, 4096)
                except OSError:  # EIO on a pty master when no one has the slave open
                    data = None
                if data == b"":
                    break
                if data:
                    self._receive(data, time.monotonic())
        self._stop_session()


def _f32(x: float) -> float:
    return max(min(x, 3.4e38), -3.4e38) if math.isfinite(x) else x


def _actuator(text: str) -> tuple[str, tuple[float, float]]:
    name, sep, rng = text.partition("=")
    lo, sep2, hi = rng.partition(":")
    try:
        if not sep or not sep2:
            raise ValueError
        return name.strip(), (float(lo), float(hi))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected NAME=LO:HI (e.g. u=-24:24), got {text!r}") from None


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m cosim.hil.emulator", description=__doc__.split("\n")[0])
    parser.add_argument("--fmu", type=Path, required=True, help="Co-Simulation FMU of the platform")
    where = parser.add_mutually_exclusive_group(required=True)
    where.add_argument("--pty", action="store_true", help="serve on a new pseudo-terminal")
    where.add_argument("--port", help="serve on this serial device")
    parser.add_argument("--baudrate", type=int, default=None,
                        help="with --port: the port's rate (default 921600); with --pty: emulate a line at this rate")
    parser.add_argument("--rate", type=float, default=None, help="tick rate in Hz (default: the FMU's step)")
    parser.add_argument("--actuator", type=_actuator, action="append", default=None, metavar="NAME=LO:HI",
                        help="a motor-command input and its limits (default u=-24:24)")
    parser.add_argument("--watchdog", type=int, default=100, metavar="MS")
    parser.add_argument("--id", default=None, help="device id reported in the handshake")
    parser.add_argument("--log", type=Path, default=None, help="CSV of the inputs applied at each tick")
    parser.add_argument("--noise", metavar="GLOB", help="feed these inputs unit white noise until a host commands (e.g. 'n_*')")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--duration", type=float, default=None, help="exit after this many seconds")
    args = parser.parse_args(argv)
    if not args.fmu.is_file():
        print(f"error: FMU not found: {args.fmu} (run `make fmus`)", file=sys.stderr)
        return 2
    actuators = dict(args.actuator or [("u", (-24.0, 24.0))])
    keep = None
    if args.pty:
        fd, slave_fd = os.openpty()
        tty.setraw(slave_fd)  # no echo, no line editing: the bytes pass as they are
        keep = slave_fd       # held open so the master never reads EIO between host connections
        port = os.ttyname(slave_fd)
    else:
        import serial

        try:
            ser = serial.Serial(args.port, args.baudrate or 921600, timeout=0)
        except serial.SerialException as exc:
            print(f"error: cannot open {args.port}: {exc}", file=sys.stderr)
            return 2
        fd, port = ser.fileno(), args.port
    try:
        emu = Emulator(args.fmu, fd, rate=args.rate, actuators=actuators, watchdog_ms=args.watchdog,
                       device_id=args.id, log_path=args.log, noise=args.noise, seed=args.seed,
                       wire_baud=args.baudrate if args.pty else None)
    except ValueError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    print(f"device: {port}", flush=True)
    print(f"  {len(emu.outputs)} telemetry, {len(emu.inputs)} command, {len(emu.params)} parameter channels; "
          f"tick {emu.period_us} us; watchdog {args.watchdog} ms", flush=True)
    signal.signal(signal.SIGTERM, lambda *_: sys.exit(0))  # terminate like Ctrl-C: log written, FMU removed
    try:
        emu.run(args.duration)
    except (KeyboardInterrupt, SystemExit):
        pass
    finally:
        emu.write_log()
        emu.plant.close()
        if keep is not None:
            os.close(keep)
    if emu.overruns:
        print(f"ticks late by more than one period: {emu.overruns}", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
