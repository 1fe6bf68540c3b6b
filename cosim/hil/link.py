"""A serial link to a HIL device (pyserial): handshake, requests, frames and link counters."""

from __future__ import annotations

import logging
import select
import struct
import time
from dataclasses import dataclass

from cosim.errors import CosimError
from cosim.hil.protocol import (VERSION, DeviceInfo, ErrorCode, Frame, FrameReader, MsgType, decode_ack, decode_channel,
                                decode_error, decode_info, encode_frame, status_text)

__all__ = ["Link", "LinkError", "LinkCounters"]

log = logging.getLogger(__name__)


def describe(f: Frame) -> str:
    """A frame as a user reads it in an error message."""
    if f.type == MsgType.TELEMETRY and len(f.payload) >= 8:
        t_us, cmd_seq, status = struct.unpack_from("<IHH", f.payload)
        return f"TELEMETRY frame {f.seq}, device time {t_us / 1e6:.6f} s, status {status_text(status)}"
    return f"{f} frame"


class LinkError(CosimError, ConnectionError):
    """The serial link failed: the port, what happened, and the last valid frame received."""

    def __init__(self, port: str, message: str, last: str | None = None) -> None:
        self.port, self.reason, self.last = port, message, last
        super().__init__(f"{port}: {message}" + (f"; last received: {last}" if last else "; nothing received"))


@dataclass
class LinkCounters:
    """Frame accounting on the receive side.

    ``dropped`` counts gaps in the device's frame sequence numbers (frames lost on the
    line or rejected as corrupt), ``duplicated`` frames whose number repeats the previous one.
    """

    frames: int = 0
    dropped: int = 0
    duplicated: int = 0
    device_errors: int = 0


class Link:
    """One open serial port speaking the protocol.

    Parameters
    ----------
    port : str
        Device path (``/dev/ttyUSB0``, ``/dev/pts/3``).
    baudrate : int
    """

    def __init__(self, port: str, baudrate: int = 921600) -> None:
        import serial

        self.port = port
        try:
            self.serial = serial.Serial(port, baudrate, timeout=0, write_timeout=1.0)
        except (serial.SerialException, ValueError) as exc:
            raise LinkError(port, f"cannot open the port: {exc}") from None
        self._fd = self.serial.fileno()
        self.reader = FrameReader()
        self.counters = LinkCounters()
        self.seq = 0
        self._last_dev_seq: int | None = None
        self.last_frame: Frame | None = None
        self.last_rx_time = time.monotonic()
        self.last_text: str | None = None
        self.last_error: str | None = None
        self.closed = False

    # --- sending ----------------------------------------------------------------------------
    def send(self, msg_type: int, payload: bytes = b"") -> tuple[int, float]:
        """Write one frame; returns its sequence number and the time it was written."""
        import serial

        seq = self.seq
        self.seq = (seq + 1) & 0xFFFF
        try:
            self.serial.write(encode_frame(msg_type, seq, payload))
        except (serial.SerialException, OSError) as exc:
            raise LinkError(self.port, f"write failed: {exc}", self.last_text) from None
        return seq, time.monotonic()

    def request(self, msg_type: int, payload: bytes = b"", timeout: float = 1.0, keep=None) -> int:
        """Send and wait for the device's ACK; returns the ACK code.

        Frames that arrive meanwhile are passed to ``keep`` (if given), else dropped.
        """
        seq, _ = self.send(msg_type, payload)
        end = time.monotonic() + timeout
        code = None
        while True:
            for f in self.receive(end):  # the whole batch: frames after the answer are kept too
                if code is None and f.type == MsgType.ACK and decode_ack(f.payload)[:2] == (msg_type, seq):
                    code = decode_ack(f.payload)[2]
                elif code is None and f.type == MsgType.ERROR and decode_error(f.payload)[1] == seq:
                    code = decode_error(f.payload)[0]
                elif keep is not None:
                    keep(f)
            if code is not None:
                return code
            if time.monotonic() >= end:
                raise LinkError(self.port, f"no answer to {MsgType.NAMES[msg_type]} within {timeout:g} s", self.last_text)

    # --- receiving --------------------------------------------------------------------------
    def receive(self, until: float) -> list[Frame]:
        """Valid frames received by ``until`` (monotonic time); returns as soon as one arrives."""
        import serial

        while True:
            wait = max(0.0, until - time.monotonic())
            try:
                ready, _, _ = select.select([self._fd], [], [], wait)
                data = self.serial.read(max(1, self.serial.in_waiting)) if ready else b""
            except (serial.SerialException, OSError) as exc:
                self.closed = True
                raise LinkError(self.port, f"the port closed or failed: {exc}", self.last_text) from None
            frames = self.reader.feed(data) if data else []
            if frames:
                now = time.monotonic()
                frames = [f for f in frames if self._account(f, now)]
                if frames:
                    return frames
            if not ready and time.monotonic() >= until:
                return []

    def _account(self, f: Frame, now: float) -> bool:
        """Count a frame; False for a duplicate, which is then ignored."""
        c = self.counters
        c.frames += 1
        if self._last_dev_seq is not None:
            gap = (f.seq - self._last_dev_seq) & 0xFFFF
            if gap == 0:
                c.duplicated += 1
                return False
            if gap < 0x8000:
                c.dropped += gap - 1
        self._last_dev_seq = f.seq
        self.last_frame, self.last_rx_time = f, now
        self.last_text = describe(f)
        if f.type == MsgType.ERROR:
            code, seq, text = decode_error(f.payload)
            c.device_errors += 1
            self.last_error = f"device error {ErrorCode.NAMES.get(code, code)} (frame {seq}): {text}"
            log.warning("%s: %s", self.port, self.last_error)
        return True

    # --- handshake --------------------------------------------------------------------------
    def handshake(self, timeout: float = 2.0) -> DeviceInfo:
        """HELLO → INFO and the channel list; raises :class:`LinkError` on silence or mismatch."""
        seq, _ = self.send(MsgType.HELLO, bytes([VERSION]))
        end = time.monotonic() + timeout
        info: DeviceInfo | None = None
        while info is None or len(info.channels) < info.n_channels:
            frames = self.receive(end)
            if not frames and time.monotonic() >= end:
                got = "nothing" if info is None else f"{len(info.channels)} of {info.n_channels} channels"
                raise LinkError(self.port, f"handshake: no complete answer to HELLO within {timeout:g} s (got {got}); "
                                f"is a device with protocol version {VERSION} on this port?", self.last_text)
            for f in frames:
                if f.type == MsgType.INFO:
                    info = decode_info(f.payload)
                    if info.version != VERSION:
                        raise LinkError(self.port, f"device speaks protocol version {info.version}, this host {VERSION}")
                elif f.type == MsgType.CHANNEL and info is not None:
                    try:
                        info.channels.append(decode_channel(f.payload))
                    except ValueError as exc:
                        raise LinkError(self.port, f"handshake: bad CHANNEL frame: {exc}") from None
                elif f.type == MsgType.ERROR and decode_error(f.payload)[1] == seq:
                    raise LinkError(self.port, f"handshake refused: {self.last_error}")
        return info

    def close(self) -> None:
        try:
            self.serial.close()
        except Exception as exc:  # closing a port that already failed
            log.debug("%s: close: %s", self.port, exc)
        self.closed = True
