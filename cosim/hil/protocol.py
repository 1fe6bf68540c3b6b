"""The host side of the HIL serial protocol (``docs/hil-protocol.md``): frames and payloads.

A frame is ``A5 5A | len | type | seq (u16) | payload (len bytes) | CRC-16 (u16)``, little
endian, the CRC being CRC-16/CCITT-FALSE (poly 0x1021, init 0xFFFF, no reflection, no final
XOR; ``binascii.crc_hqx``) over ``len`` to the end of the payload. :class:`FrameReader`
finds frames in an arbitrary byte stream, counts what it has to throw away and resyncs on
the next sync pair. The emulator has its own byte-at-a-time decoder
(:mod:`cosim.hil.firmware`), so a mistake here cannot hide behind a shared parser.
"""

from __future__ import annotations

import binascii
import struct
from dataclasses import dataclass, field

__all__ = [
    "VERSION", "SYNC", "HEADER", "OVERHEAD", "MAX_PAYLOAD", "MsgType", "Status", "ErrorCode", "Direction", "Kind",
    "Frame", "FrameReader", "Channel", "DeviceInfo", "Telemetry", "crc16", "encode_frame", "decode_info",
    "decode_channel", "decode_telemetry", "decode_ack", "decode_error", "encode_command", "encode_set_param",
    "status_text",
]

VERSION = 1
SYNC = b"\xa5\x5a"
HEADER = 6                 # sync (2) + len + type + seq (2)
OVERHEAD = HEADER + 2      # + CRC
MAX_PAYLOAD = 250


class MsgType:
    """Message types (one byte)."""

    HELLO = 0x01      # host -> device: u8 version
    INFO = 0x02       # device -> host: version, channel count, period, watchdog, id
    CHANNEL = 0x03    # device -> host: one channel of the list
    ACK = 0x05        # device -> host: u8 type, u16 seq, u8 code
    HEARTBEAT = 0x06  # both ways; device -> host carries u16 status
    SET_PARAM = 0x10  # host -> device: u16 index, f64 value
    MODE = 0x11       # host -> device: u8 0 idle / 1 stream
    ARM = 0x12        # host -> device: u8 1 arm / 0 disarm
    COMMAND = 0x13    # host -> device: f32 per input channel
    TELEMETRY = 0x20  # device -> host: u32 t_us, u16 cmd_seq, u16 status, f32 per output channel
    ERROR = 0x7F      # device -> host: u8 code, u16 seq, text

    NAMES = {1: "HELLO", 2: "INFO", 3: "CHANNEL", 5: "ACK", 6: "HEARTBEAT", 0x10: "SET_PARAM", 0x11: "MODE",
             0x12: "ARM", 0x13: "COMMAND", 0x20: "TELEMETRY", 0x7F: "ERROR"}


class Status:
    """Bits of the device status word in TELEMETRY and HEARTBEAT."""

    ARMED = 1 << 0
    STREAMING = 1 << 1
    WATCHDOG = 1 << 2     # commands stopped: actuators switched off until the next ARM
    CLAMPED = 1 << 3      # a command of this period was clamped to its channel's limits
    STALE = 1 << 4        # no new command arrived for this tick: the previous one was applied again
    RX_ERROR = 1 << 5     # the device dropped a corrupt frame since the last telemetry
    FAULT = 1 << 6        # the plant failed (the emulator's FMU returned an error)

    NAMES = {ARMED: "armed", STREAMING: "streaming", WATCHDOG: "watchdog", CLAMPED: "clamped", STALE: "stale",
             RX_ERROR: "rx-error", FAULT: "fault"}


class ErrorCode:
    """Codes of ACK and ERROR frames (0 = OK)."""

    OK = 0
    BAD_FRAME = 1      # CRC or length wrong
    UNKNOWN_TYPE = 2
    BAD_LENGTH = 3     # payload length does not fit the message type
    BAD_INDEX = 4      # no such parameter
    NOT_ALLOWED = 5    # e.g. SET_PARAM while streaming, COMMAND while idle
    VERSION = 6
    PLANT = 7          # the plant failed
    WATCHDOG = 8       # commands stopped for longer than the watchdog time

    NAMES = {0: "ok", 1: "bad frame", 2: "unknown type", 3: "bad length", 4: "bad index", 5: "not allowed",
             6: "version", 7: "plant failure", 8: "watchdog"}


class Direction:
    OUT = 0     # telemetry: device -> host
    IN = 1      # command: host -> device
    PARAM = 2   # parameter, set before streaming


class Kind:
    SENSOR = 0
    ACTUATOR = 1     # switched off by disarm and the watchdog
    ENVIRONMENT = 2  # what the real platform would feel physically (base motion, noise)

    NAMES = {0: "sensor", 1: "actuator", 2: "environment"}


def crc16(data: bytes) -> int:
    """CRC-16/CCITT-FALSE of ``data`` (check value of ``b"123456789"``: 0x29B1)."""
    return binascii.crc_hqx(data, 0xFFFF)


def encode_frame(msg_type: int, seq: int, payload: bytes = b"") -> bytes:
    """One frame, ready to write."""
    if len(payload) > MAX_PAYLOAD:
        raise ValueError(f"payload of {len(payload)} bytes exceeds {MAX_PAYLOAD}")
    body = struct.pack("<BBH", len(payload), msg_type, seq & 0xFFFF) + payload
    return SYNC + body + struct.pack("<H", crc16(body))


def status_text(status: int) -> str:
    """``"armed|streaming"`` for a status word."""
    return "|".join(n for bit, n in Status.NAMES.items() if status & bit) or "none"


@dataclass(frozen=True)
class Frame:
    type: int
    seq: int
    payload: bytes

    def __str__(self) -> str:
        return f"{MsgType.NAMES.get(self.type, hex(self.type))} seq {self.seq} ({len(self.payload)} B)"


class FrameReader:
    """Split a byte stream into valid frames, counting and skipping everything else.

    Attributes
    ----------
    corrupt : int
        Candidate frames rejected (bad CRC, payload longer than allowed); the reader then
        resumes its search one byte after the rejected sync pair.
    skipped_bytes : int
        Bytes outside any valid frame (garbage, remains of rejected frames).
    """

    def __init__(self) -> None:
        self._buf = bytearray()
        self.corrupt = 0
        self.skipped_bytes = 0

    def feed(self, data: bytes) -> list[Frame]:
        """Add received bytes; return the complete valid frames among everything received."""
        buf = self._buf
        buf += data
        frames = []
        while True:
            i = buf.find(SYNC)
            if i < 0:
                keep = 1 if buf.endswith(SYNC[:1]) else 0  # a sync pair split across reads
                self.skipped_bytes += len(buf) - keep
                del buf[: len(buf) - keep]
                break
            if i:
                self.skipped_bytes += i
                del buf[:i]
            if len(buf) < HEADER:
                break
            n = buf[2]
            if n > MAX_PAYLOAD:
                self._reject()
                continue
            end = HEADER + n + 2
            if len(buf) < end:
                break
            body = bytes(buf[2:HEADER + n])
            (crc,) = struct.unpack_from("<H", buf, HEADER + n)
            if crc != crc16(body):
                self._reject()
                continue
            frames.append(Frame(body[1], body[2] | body[3] << 8, body[4:]))
            del buf[:end]
        return frames

    def _reject(self) -> None:
        self.corrupt += 1
        self.skipped_bytes += 1
        del self._buf[:1]

    @property
    def pending(self) -> int:
        """Bytes held back waiting for the rest of a frame."""
        return len(self._buf)


@dataclass(frozen=True)
class Channel:
    """One entry of the device's channel list."""

    index: int
    direction: int
    kind: int
    name: str
    unit: str
    min: float
    max: float

    @property
    def direction_name(self) -> str:
        return ("telemetry", "command", "parameter")[self.direction]


@dataclass
class DeviceInfo:
    """What the handshake told: version, tick period, watchdog, id and the channel list."""

    version: int
    n_channels: int
    period_us: int
    watchdog_ms: int
    device_id: str
    channels: list[Channel] = field(default_factory=list)

    def of(self, direction: int) -> list[Channel]:
        """Channels of one direction, in index order (the order of the payload values)."""
        return sorted((c for c in self.channels if c.direction == direction), key=lambda c: c.index)


@dataclass(frozen=True)
class Telemetry:
    seq: int
    t_us: int
    cmd_seq: int
    status: int
    values: tuple[float, ...]


def decode_info(p: bytes) -> DeviceInfo:
    version, n, period, watchdog = struct.unpack_from("<BHIH", p)
    return DeviceInfo(version, n, period, watchdog, p[9:].decode("utf-8", "replace"))


def decode_channel(p: bytes) -> Channel:
    index, direction, kind, lo, hi, nlen = struct.unpack_from("<HBBffB", p)
    name = p[13:13 + nlen].decode("utf-8", "replace")
    unit = p[13 + nlen:].decode("utf-8", "replace")
    if direction not in (Direction.OUT, Direction.IN, Direction.PARAM) or kind not in Kind.NAMES:
        raise ValueError(f"channel {name!r}: direction {direction} / kind {kind} out of range")
    return Channel(index, direction, kind, name, unit, lo, hi)


def decode_telemetry(frame: Frame, n_values: int) -> Telemetry:
    p = frame.payload
    if len(p) != 8 + 4 * n_values:
        raise ValueError(f"TELEMETRY of {len(p)} bytes, expected {8 + 4 * n_values} for {n_values} channels")
    t_us, cmd_seq, status = struct.unpack_from("<IHH", p)
    return Telemetry(frame.seq, t_us, cmd_seq, status, struct.unpack_from(f"<{n_values}f", p, 8))


def decode_ack(p: bytes) -> tuple[int, int, int]:
    """``(type, seq, code)`` of an ACK."""
    return struct.unpack("<BHB", p)


def decode_error(p: bytes) -> tuple[int, int, str]:
    """``(code, seq, text)`` of an ERROR."""
    code, seq = struct.unpack_from("<BH", p)
    return code, seq, p[3:].decode("utf-8", "replace")


def encode_command(values) -> bytes:
    return struct.pack(f"<{len(values)}f", *values)


def encode_set_param(index: int, value: float) -> bytes:
    return struct.pack("<Hd", index, value)
