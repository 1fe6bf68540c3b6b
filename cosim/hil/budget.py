"""What a loop step costs on the wire: bytes, transmission time and the highest loop rate.

Serial 8N1 sends 10 bits per byte. Per step the host sends one COMMAND (8 bytes of frame
plus 4 per command channel) and the device one TELEMETRY (8 + 8 + 4 per telemetry
channel). Full duplex, so the *throughput* limit is the longer of the two frames; for the
one-tick delay the adapter assumes, a step's telemetry and the next command must both
cross within one tick (plus the host's compute time, measured separately).
"""

from __future__ import annotations

from dataclasses import dataclass

from cosim.hil.protocol import OVERHEAD

__all__ = ["Budget", "budget", "table", "CONFIGURATIONS"]

BITS_PER_BYTE = 10  # start + 8 data + stop

#: (name, command channels, telemetry channels)
CONFIGURATIONS = (
    ("pitch axis, real platform: u; f_x, f_z, w_gyro, phi_enc, i_m", 1, 5),
    ("three-axis platform: 3 motors; 3 accel, 3 gyro, 3 encoders, 3 currents", 3, 12),
    ("PitchAxis emulator: all 13 FMU inputs; all 9 outputs", 13, 9),
)


@dataclass(frozen=True)
class Budget:
    baudrate: int
    command_bytes: int
    telemetry_bytes: int

    @property
    def command_s(self) -> float:
        return self.command_bytes * BITS_PER_BYTE / self.baudrate

    @property
    def telemetry_s(self) -> float:
        return self.telemetry_bytes * BITS_PER_BYTE / self.baudrate

    @property
    def round_trip_s(self) -> float:
        """Wire time of one telemetry frame and one command frame."""
        return self.command_s + self.telemetry_s

    @property
    def max_rate_one_tick(self) -> float:
        """Highest loop rate at which both frames fit in one tick (host time not included)."""
        return 1.0 / self.round_trip_s

    @property
    def max_rate_throughput(self) -> float:
        """Highest rate the line carries at all (the longer frame per tick, full duplex)."""
        return 1.0 / max(self.command_s, self.telemetry_s)


def budget(n_command: int, n_telemetry: int, baudrate: int) -> Budget:
    """Bytes and times of one step with ``n_command`` and ``n_telemetry`` float32 channels."""
    return Budget(baudrate, OVERHEAD + 4 * n_command, OVERHEAD + 8 + 4 * n_telemetry)


def table(baudrates: tuple[int, ...] = (115200, 921600)) -> str:
    """The Markdown table of ``docs/hil-protocol.md`` (``python -m cosim.hil budget``)."""
    lines = ["| channels (command; telemetry) | baud | COMMAND + TELEMETRY bytes | wire time per step | "
             "highest rate, one-tick delay | highest rate, throughput |", "|---|---|---|---|---|---|"]
    for name, n_cmd, n_tel in CONFIGURATIONS:
        for baud in baudrates:
            b = budget(n_cmd, n_tel, baud)
            lines.append(f"| {name} | {baud} | {b.command_bytes} + {b.telemetry_bytes} | {1e3 * b.round_trip_s:.3f} ms "
                         f"| {b.max_rate_one_tick:.0f} Hz | {b.max_rate_throughput:.0f} Hz |")
    return "\n".join(lines)
