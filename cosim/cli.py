"""Command line: ``python -m cosim run SCENARIO [--out DIR] [--set slave.var=value ...] ...`` (a TOML
scenario or a ``.ssp``) and ``python -m cosim export SCENARIO --out SYSTEM.ssp``."""

from __future__ import annotations

import argparse
import json
import logging
import sys
import tomllib
from pathlib import Path
from typing import Any

from cosim.errors import ScenarioError, SlaveError

__all__ = ["main"]


def _value(text: str) -> Any:
    """Parse a --set value as TOML (numbers, true/false, "strings"); bare words stay strings."""
    try:
        return tomllib.loads(f"v = {text}")["v"]
    except tomllib.TOMLDecodeError:
        return text


def _parse_set(items: list[str]) -> dict[str, Any]:
    out = {}
    for item in items:
        key, sep, val = item.partition("=")
        if not sep or "." not in key:
            raise ScenarioError(f"--set {item!r}: expected slave.variable=value")
        out[key.strip()] = _value(val.strip())
    return out


def _write(result, out: Path, fmt: str, plot: list[str] | None, stem: str) -> list[Path]:
    out.mkdir(parents=True, exist_ok=True)
    files = [result.save(out / f"{stem}.{fmt}", fmt)]
    names = [n for n in (plot or []) if n in result.names] or None
    files.append(out / f"{stem}.png")
    result.plot(files[-1], names, title=result.info.get("title") or stem)
    stats = result.statistics.as_dict() if result.statistics else {}
    (out / f"{stem}.json").write_text(json.dumps({"info": result.info, "statistics": stats}, indent=2, default=str))
    files.append(out / f"{stem}.json")
    return files


def _export(scenario: Path, out: Path) -> int:
    from cosim.api import load
    from cosim.ssp import save_ssp

    try:
        print(f"wrote {save_ssp(load(scenario), out)}")
    except ScenarioError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    return 0


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m cosim", description="Co-simulation master")
    sub = parser.add_subparsers(dest="command", required=True)
    run = sub.add_parser("run", help="run a scenario and write results and a plot")
    run.add_argument("scenario", type=Path)
    run.add_argument("--out", type=Path, default=None, help="output folder (default: experiments/out/<scenario>)")
    run.add_argument("--set", action="append", default=[], metavar="SLAVE.VAR=VALUE", help="parameter or start value")
    run.add_argument("--stop-time", type=float, default=None)
    run.add_argument("--step-size", type=float, default=None)
    run.add_argument("--format", choices=["csv", "parquet", "mat"], default="csv")
    run.add_argument("--real-time", nargs="?", const=1.0, type=float, default=None, metavar="FACTOR",
                     help="pace to real time (or to FACTOR x real time)")
    run.add_argument("--seed", type=int, default=None)
    run.add_argument("--hil", action="append", default=[], metavar="SLAVE=PORT",
                     help="replace an FMU slave by the device on a serial port (docs/hil-protocol.md)")
    run.add_argument("--no-progress", action="store_true")
    run.add_argument("-v", "--verbose", action="count", default=0)
    export = sub.add_parser("export", help="write a scenario of FMUs as a System Structure Package (.ssp)")
    export.add_argument("scenario", type=Path)
    export.add_argument("--out", type=Path, required=True, metavar="SYSTEM.ssp")
    args = parser.parse_args(argv)
    if args.command == "export":
        return _export(args.scenario, args.out)
    logging.basicConfig(level=logging.WARNING - 10 * min(args.verbose, 2), format="%(levelname)s %(name)s: %(message)s")

    from cosim.api import load, prepare

    stem = args.scenario.stem
    out = args.out or Path("experiments/out") / stem
    try:
        scenario = args.scenario
        if args.hil:
            from cosim.hil.scenario import parse_hil, use_serial
            from cosim.scenario import load_scenario

            scenario = load_scenario(args.scenario)
            use_serial(scenario, parse_hil(args.hil))
        execution = prepare(scenario, stop_time=args.stop_time, step_size=args.step_size,
                            start_values=_parse_set(args.set), real_time=args.real_time, seed=args.seed,
                            progress=not args.no_progress)
    except ScenarioError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    plot = load(args.scenario).plot
    try:
        result = execution.run()
    except SlaveError as exc:
        print(f"error: {exc}", file=sys.stderr)
        if exc.result is not None and len(exc.result):
            files = _write(exc.result, out, args.format, plot, stem)
            print(f"results recorded up to t = {exc.result.time[-1]:.6g} s saved: {', '.join(map(str, files))}", file=sys.stderr)
        return 1
    files = _write(result, out, args.format, plot, stem)
    print(result.statistics.summary())
    if result.status == "terminated":
        print(f"note: slave {result.info['terminated_by']!r} asked to terminate at t = "
              f"{result.info['termination_time']:.9g} s; the run ended there (last row at t = {result.time[-1]:.9g} s)")
    print("wrote " + ", ".join(map(str, files)))
    return 0
