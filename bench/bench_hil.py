"""HIL against the emulator on a pty: real-time factor, deadline misses, latency at 1 kHz and 200 Hz.

The same study as ``make hil-emulated`` (``cosim.hil.report``), written to ``bench/out/hil/``.
"""

from __future__ import annotations

from cosim.hil.report import run as run_report


def run() -> dict:
    result = run_report("bench/out/hil")
    return {"runs": {str(k): v for k, v in result["runs"].items()}, "summary": result["summary"]}
