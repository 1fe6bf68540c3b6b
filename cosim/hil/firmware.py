"""The device side of the protocol, written the way firmware would be (``docs/hil-protocol.md``).

Deliberately independent of :mod:`cosim.hil.protocol`: a byte-at-a-time receive state
machine (what a UART interrupt runs), a bitwise CRC-16/CCITT-FALSE, and payload layouts
written from the document. The emulator uses only this module to talk, so a bug in the
host's parser or encoder shows up as a failing link instead of being mirrored.
"""

from __future__ import annotations

import struct
from collections import deque

__all__ = ["crc16_bitwise", "ByteDecoder", "frame", "pack", "unpack"]

_SYNC0, _SYNC1 = 0xA5, 0x5A
_MAX_LEN = 250


def crc16_bitwise(data: bytes, crc: int = 0xFFFF) -> int:
    """CRC-16/CCITT-FALSE, shift-register form (poly 0x1021, init 0xFFFF, MSB first)."""
    for byte in data:
        crc ^= byte << 8
        for _ in range(8):
            crc = ((crc << 1) ^ 0x1021) if crc & 0x8000 else crc << 1
            crc &= 0xFFFF
    return crc


def frame(msg_type: int, seq: int, payload: bytes = b"") -> bytes:
    """Encode one frame: sync, len, type, seq, payload, CRC over len..payload."""
    body = bytes([len(payload), msg_type, seq & 0xFF, (seq >> 8) & 0xFF]) + payload
    crc = crc16_bitwise(body)
    return bytes([_SYNC0, _SYNC1]) + body + bytes([crc & 0xFF, crc >> 8])


class ByteDecoder:
    """Receive state machine: feed bytes one at a time, get ``(type, seq, payload)`` tuples.

    On a CRC error the decoder goes back to hunting for the sync pair from the byte after
    the first sync byte, like firmware that keeps a small ring buffer would.

    Attributes
    ----------
    errors : int
        Frames rejected (bad CRC or length).
    """

    def __init__(self) -> None:
        self.errors = 0
        self._state = 0
        self._frame = bytearray()

    def feed(self, data: bytes) -> list[tuple[int, int, bytes]]:
        out = []
        pending = deque(data)
        while pending:
            byte = pending.popleft()
            st = self._state
            if st == 0:
                self._state = 1 if byte == _SYNC0 else 0
            elif st == 1:
                if byte == _SYNC1:
                    self._state, self._frame = 2, bytearray()
                else:
                    self._state = 1 if byte == _SYNC0 else 0
            else:
                f = self._frame
                f.append(byte)
                if len(f) == 1 and f[0] > _MAX_LEN:
                    self._resync(pending)
                elif len(f) >= 6 and len(f) == f[0] + 6:
                    n = f[0]
                    crc = f[n + 4] | f[n + 5] << 8
                    if crc == crc16_bitwise(bytes(f[: n + 4])):
                        out.append((f[1], f[2] | f[3] << 8, bytes(f[4: n + 4])))
                        self._state = 0
                    else:
                        self._resync(pending)
        return out

    def _resync(self, pending: deque) -> None:
        """Reject the frame and rescan its bytes (those after the sync pair) for the next one."""
        self.errors += 1
        rescan = self._frame
        self._state, self._frame = 0, bytearray()
        pending.extendleft(reversed(rescan))


def pack(fmt: str, *values) -> bytes:
    """``struct.pack`` with the little-endian prefix every payload uses."""
    return struct.pack("<" + fmt, *values)


def unpack(fmt: str, payload: bytes) -> tuple:
    return struct.unpack("<" + fmt, payload)
