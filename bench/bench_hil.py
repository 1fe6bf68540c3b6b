"""HIL against the emulator on a pty: real-time factor, deadline misses, latency at 1 kHz and 200 Hz.

The same study as ``make hil-emulated`` (``cosim.hil.report``), written to ``bench/out/hil/``;
its figures are the README's generated block ``hil``.
"""

from __future__ import annotations

from pathlib import Path

from bench.docs import write_block
from cosim.hil.report import readme_block
from cosim.hil.report import run as run_report

README = Path(__file__).resolve().parents[1] / "README.md"


def run() -> dict:
    result = run_report("bench/out/hil")
    write_block(README, "hil", readme_block(result))
    return {"runs": {str(k): v for k, v in result["runs"].items()}, "summary": result["summary"]}
