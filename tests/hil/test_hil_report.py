"""The README's generated HIL block, from a study result (no emulator needed)."""

from __future__ import annotations

from cosim.hil.report import readme_block


def _row(rtf, late_cmds, load):
    return {"steps": 1000, "real_time_factor": rtf, "late_frames": 2, "late_commands": late_cmds,
            "latency_ms": {"p50": 0.9, "p99": 1.2, "max": 3.0}, "rms_hil_fmu": 1e-4, "rms_replay_fmu": 9e-5,
            "rms_delayed_fmu": 5e-5, "rms_late_hil_replay": 2e-5, "load_average": load}   # as cosim.hil.report._row


def test_the_block_gives_each_rate_its_median_and_range_and_the_latency_figures():
    result = {"runs": {1000.0: [_row(1.0001, 4, (0.2, 0.4)), _row(1.0003, 6, (0.4, 0.5)), _row(1.0002, 5, (0.5, 1.1))]},
              "max_on_time_hil_replay": 3.6e-9, "repeats": 3}
    text = readme_block(result)
    assert "3 runs per rate" in text and "load average 0.2–1.1" in text
    row = next(line for line in text.splitlines() if line.startswith("| 1000 Hz"))
    # median (min–max) over the repeats; commands in % of the steps
    assert "| 1.0002 (1.0001–1.0003) |" in row and "| 0.5 (0.4–0.6) |" in row
    assert "within 3.6e-09 rad" in text and "5e-05 rad at 1000 Hz" in text and "0.5 % of the commands at 1000 Hz" in text
