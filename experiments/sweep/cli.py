"""Command line of the sweep engine.

::

    python -m experiments.sweep run FILE [--workers N] [--scheduler ADDR] [--out DIR] [--retry-failed]
                                         [--tls-ca-file F --tls-cert F --tls-key F]
    python -m experiments.sweep summary OUT
"""

from __future__ import annotations

import argparse
import logging
import sys
from pathlib import Path

from experiments.sweep.errors import SweepError

__all__ = ["main"]


def _security(args: argparse.Namespace):
    """dask Security from the --tls-* options, or None to use dask's configuration."""
    if not (args.tls_ca_file or args.tls_cert or args.tls_key):
        return None
    from distributed.security import Security

    return Security(tls_ca_file=args.tls_ca_file, tls_client_cert=args.tls_cert, tls_client_key=args.tls_key,
                    require_encryption=True)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m experiments.sweep", description="Parameter sweeps on Dask")
    sub = parser.add_subparsers(dest="command", required=True)
    run = sub.add_parser("run", help="run a sweep (only the runs not done yet), then summarize it")
    run.add_argument("sweep", type=Path)
    run.add_argument("--workers", type=int, default=None, help="LocalCluster worker processes (default: CPUs)")
    run.add_argument("--scheduler", default=None, metavar="ADDR", help="existing cluster, e.g. tcp://host:8786")
    run.add_argument("--out", type=Path, default=None, help="sweep folder (default: experiments/out/sweeps/<name>)")
    run.add_argument("--retry-failed", action="store_true", help="run failed and timed-out runs again")
    run.add_argument("--no-progress", action="store_true")
    run.add_argument("--no-summary", action="store_true")
    for opt, what in (("--tls-ca-file", "CA certificate"), ("--tls-cert", "client certificate"),
                      ("--tls-key", "client private key")):
        run.add_argument(opt, default=None, metavar="FILE", help=f"{what} for a tls:// scheduler")
    summ = sub.add_parser("summary", help="write summary.md and PNGs of a sweep folder")
    summ.add_argument("out", type=Path)
    args = parser.parse_args(argv)
    logging.basicConfig(level=logging.WARNING, format="%(levelname)s %(name)s: %(message)s")

    from experiments.sweep.summary import summarize

    try:
        if args.command == "run":
            from experiments.sweep.engine import default_out, run_sweep
            from experiments.sweep.spec import load_sweep

            if args.workers is not None and args.workers < 1:
                raise SweepError(f"--workers must be at least 1, got {args.workers}")
            sw = load_sweep(args.sweep)
            out = args.out or default_out(sw)
            df = run_sweep(sw, workers=args.workers, scheduler=args.scheduler, out=out,
                           progress=not args.no_progress, security=_security(args), retry_failed=args.retry_failed)
            counts = df["status"].value_counts().to_dict()
            print(f"{len(df)} runs: " + ", ".join(f"{v} {k}" for k, v in sorted(counts.items())) + f"; wrote {out}/runs.parquet")
            if not args.no_summary:
                print(f"wrote {summarize(out)}")
        else:
            print(f"wrote {summarize(args.out)}")
    except SweepError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("interrupted: the finished runs are recorded; run the same command again to resume", file=sys.stderr)
        return 130
    return 0
