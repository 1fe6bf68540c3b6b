"""The frame format, checked against the document and between the two independent codecs."""

from __future__ import annotations

import binascii
import random

import pytest

from cosim.hil import firmware, protocol
from cosim.hil.protocol import FrameReader, MsgType, encode_command, encode_frame

# the example frame printed in docs/hil-protocol.md: COMMAND, seq 7, values 1.0 and 2.0
DOC_FRAME = bytes.fromhex("a5 5a 08 13 07 00 00 00 80 3f 00 00 00 40 9f 5b")


def test_crc_is_ccitt_false():
    # the catalogue check value of CRC-16/CCITT-FALSE, in both implementations
    assert protocol.crc16(b"123456789") == 0x29B1
    assert firmware.crc16_bitwise(b"123456789") == 0x29B1
    data = bytes(range(256)) * 3
    assert protocol.crc16(data) == firmware.crc16_bitwise(data) == binascii.crc_hqx(data, 0xFFFF)


def test_document_example_frame():
    assert encode_frame(MsgType.COMMAND, 7, encode_command([1.0, 2.0])) == DOC_FRAME
    assert firmware.frame(0x13, 7, firmware.pack("2f", 1.0, 2.0)) == DOC_FRAME
    (f,) = FrameReader().feed(DOC_FRAME)
    assert (f.type, f.seq, firmware.unpack("2f", f.payload)) == (0x13, 7, (1.0, 2.0))
    assert firmware.ByteDecoder().feed(DOC_FRAME) == [(0x13, 7, f.payload)]


def _damaged_stream(seed: int, n: int = 400):
    """Valid frames with garbage, bit flips, truncations and duplicates between them."""
    rng = random.Random(seed)
    stream, intact = bytearray(), []
    for i in range(n):
        payload = rng.randbytes(rng.randrange(0, 60))
        f = encode_frame(rng.choice([0x13, 0x20, 0x05]), i, payload)
        fault = rng.random()
        if fault < 0.15:
            b = bytearray(f)
            bit = rng.randrange(8 * len(b))
            b[bit // 8] ^= 1 << bit % 8
            stream += b
        elif fault < 0.25:
            stream += f[: rng.randrange(1, len(f))]
        elif fault < 0.35:
            stream += rng.randbytes(rng.randrange(1, 40)) + f
            intact.append((f[3], i, payload))
        elif fault < 0.40:
            stream += f + f
            intact += [(f[3], i, payload)] * 2
        else:
            stream += f
            intact.append((f[3], i, payload))
    return bytes(stream), intact


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_no_damaged_frame_is_accepted_and_every_intact_one_is(seed):
    stream, intact = _damaged_stream(seed)
    rng = random.Random(seed + 100)
    reader, decoder = FrameReader(), firmware.ByteDecoder()
    host, device = [], []
    i = 0
    while i < len(stream):  # arbitrary read sizes, as a serial port delivers them
        k = rng.randrange(1, 300)
        host += [(f.type, f.seq, f.payload) for f in reader.feed(stream[i:i + k])]
        device += decoder.feed(stream[i:i + k])
        i += k
    assert host == intact
    assert device == intact
    assert reader.corrupt > 0 and decoder.errors > 0


def test_reader_rejects_oversized_length_and_resyncs():
    good = encode_frame(0x20, 1, b"abc")
    junk = b"\xa5\x5a\xff" + b"\x00" * 10  # length 255 > MAX_PAYLOAD
    r = FrameReader()
    assert [f.payload for f in r.feed(junk + good)] == [b"abc"]
    assert r.corrupt == 1


def test_document_cost_table_is_the_generated_one():
    from pathlib import Path

    from cosim.hil.budget import budget, table

    doc = (Path(__file__).resolve().parents[2] / "docs" / "hil-protocol.md").read_text()
    assert table() in doc
    assert DOC_FRAME.hex(" ") in doc
    # the arithmetic, by hand: 1 command and 5 telemetry channels at 115200 baud, 8N1
    b = budget(1, 5, 115200)
    assert (b.command_bytes, b.telemetry_bytes) == (8 + 4, 8 + 8 + 20)
    assert b.round_trip_s == pytest.approx(48 * 10 / 115200)
