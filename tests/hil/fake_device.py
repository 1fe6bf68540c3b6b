"""A scripted device on a real pty, for the adapter's robustness tests.

It speaks the protocol through the device-side codec (:mod:`cosim.hil.firmware`), streams
telemetry whose one channel ``y`` is its own clock in seconds (so every accepted value can
be checked against its time), records the commands it receives, and lets a test damage
the telemetry stream frame by frame (``mangle(n, frame) -> bytes``) or fall silent.
"""

from __future__ import annotations

import os
import select
import struct
import threading
import time
import tty

from cosim.hil.firmware import ByteDecoder, frame

HELLO, INFO, CHANNEL, ACK, SET_PARAM, MODE, ARM, COMMAND, TELEMETRY = 1, 2, 3, 5, 0x10, 0x11, 0x12, 0x13, 0x20


class FakeDevice(threading.Thread):
    """Channels: telemetry ``y`` (and ``extra``), command ``u`` (actuator), ``d`` (environment), parameter ``k``."""

    def __init__(self, *, period_us: int = 1000, mangle=None, silent_after: int | None = None,
                 inputs=(("u", 1), ("d", 2))) -> None:
        super().__init__(daemon=True)
        self.master, slave = os.openpty()
        tty.setraw(slave)
        self._slave = slave
        self.port = os.ttyname(slave)
        self.period_us = period_us
        self.mangle = mangle or (lambda n, f: f)
        self.silent_after = silent_after
        self.inputs = list(inputs)
        self.commands: list[tuple[int, tuple[float, ...]]] = []
        self.received: list[int] = []
        self.params: dict[int, float] = {}
        self.seq = 0
        self.streaming = False
        self.n = 0
        self._halt = threading.Event()
        self._closing = threading.Lock()
        os.set_blocking(self.master, False)

    def send(self, msg_type: int, payload: bytes = b"") -> bytes:
        f = frame(msg_type, self.seq, payload)
        self.seq = (self.seq + 1) & 0xFFFF
        return f

    def write(self, data: bytes) -> None:
        try:
            os.write(self.master, data)
        except BlockingIOError:
            pass

    def channels(self) -> list[bytes]:
        items = [(0, 0, 0, "y", "s"), (1, 0, 0, "extra", "1")]
        items += [(i, 1, kind, name, "V") for i, (name, kind) in enumerate(self.inputs)]
        items += [(0, 2, 0, "k", "1")]
        return [self.send(CHANNEL, struct.pack("<HBBffB", i, d, k, -24.0, 24.0, len(n)) + n.encode() + u.encode())
                for i, d, k, n, u in items]

    def handle(self, t: int, seq: int, p: bytes) -> None:
        self.received.append(t)
        if t == HELLO:
            n = 3 + len(self.inputs)
            self.write(self.send(INFO, struct.pack("<BHIH", 1, n, self.period_us, 100) + b"fake") + b"".join(self.channels()))
        elif t in (SET_PARAM, MODE, ARM):
            if t == SET_PARAM:
                index, value = struct.unpack("<Hd", p)
                self.params[index] = value
            if t == MODE:
                self.streaming = p == b"\x01"
                self.t0, self.n = time.monotonic(), 0
            self.write(self.send(ACK, struct.pack("<BHB", t, seq, 0)))
        elif t == COMMAND:
            self.commands.append((seq, struct.unpack(f"<{len(self.inputs)}f", p)))

    def run(self) -> None:
        dec = ByteDecoder()
        period = self.period_us / 1e6
        while not self._halt.is_set():
            wait = 0.05
            if self.streaming:
                due = self.t0 + self.n * period
                wait = due - time.monotonic()
                if wait <= 0:
                    if self.silent_after is None or self.n < self.silent_after:
                        cmd = self.commands[-1][0] if self.commands else 0xFFFF
                        t_us = self.n * self.period_us
                        f = self.send(TELEMETRY, struct.pack("<IHH2f", t_us, cmd, 3, t_us / 1e6, 1.0))
                        self.write(self.mangle(self.n, f))
                    self.n += 1
                    continue
            r, _, _ = select.select([self.master], [], [], max(0.0, wait))
            if r:
                try:
                    data = os.read(self.master, 4096)
                except OSError:
                    continue
                for t, seq, p in dec.feed(data):
                    self.handle(t, seq, p)

    def hang_up(self) -> None:
        """Stop and close the pty's master side, as a device unplugged mid-run."""
        self._halt.set()
        self.join(2)
        with self._closing:  # the test's timer and the fixture's teardown may both hang up
            if self.master is not None:
                os.close(self.master)
                self.master = None

    def close(self) -> None:
        self.hang_up()
        if self._slave is not None:
            os.close(self._slave)
            self._slave = None
