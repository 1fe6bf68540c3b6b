"""``python -m cosim.hil record|emulated|budget``: record telemetry; the emulated levelling study; link budget.

::

    python -m cosim.hil record --port /dev/ttyUSB0 --duration 3600 --out static.csv [--baudrate 921600]
    python -m cosim.hil emulated --out bench/out/hil [--rates 1000 200] [--stop-time 10]
    python -m cosim.hil budget          # bytes, wire time and highest loop rate per step

(The emulator itself is ``python -m cosim.hil.emulator``.)
"""

from __future__ import annotations

import argparse
import logging
import sys
from pathlib import Path

from cosim.errors import CosimError


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m cosim.hil", description=__doc__.split("\n")[0])
    sub = parser.add_subparsers(dest="command", required=True)
    rec = sub.add_parser("record", help="log raw telemetry to CSV or Parquet (actuators disarmed)")
    rec.add_argument("--port", required=True)
    rec.add_argument("--duration", type=float, required=True, metavar="SECONDS")
    rec.add_argument("--out", type=Path, required=True, help="FILE.csv or FILE.parquet")
    rec.add_argument("--baudrate", type=int, default=921600)
    rec.add_argument("--no-progress", action="store_true")
    emu = sub.add_parser("emulated", help="levelling against the emulator at several rates, with a report")
    emu.add_argument("--out", type=Path, default=Path("bench/out/hil"))
    emu.add_argument("--scenario", type=Path, default=Path("experiments/scenarios/pitch_levelling.toml"))
    emu.add_argument("--rates", type=float, nargs="+", default=[1000.0, 200.0], metavar="HZ")
    emu.add_argument("--repeats", type=int, default=3)
    emu.add_argument("--stop-time", type=float, default=None)
    sub.add_parser("budget", help="print the link budget table of docs/hil-protocol.md")
    args = parser.parse_args(argv)
    logging.basicConfig(level=logging.WARNING, format="%(levelname)s %(name)s: %(message)s")
    if args.command == "record":
        from cosim.hil.record import record

        if args.duration <= 0:
            print("error: --duration must be positive", file=sys.stderr)
            return 2
        try:
            path = record(args.port, args.duration, args.out, baudrate=args.baudrate, progress=not args.no_progress)
        except ValueError as exc:
            print(f"error: {exc}", file=sys.stderr)
            return 2
        except CosimError as exc:
            print(f"error: {exc}", file=sys.stderr)
            return 1
        print(f"wrote {path}")
        return 0
    if args.command == "budget":
        from cosim.hil.budget import table

        print(table())
        return 0
    from cosim.hil.report import run

    try:
        result = run(args.out, scenario=args.scenario, rates=tuple(args.rates), repeats=args.repeats,
                     stop_time=args.stop_time)
    except CosimError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 1
    print(Path(result["report"]).read_text())
    print(f"wrote {result['report']}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
