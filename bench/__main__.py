"""Run every benchmark module and write ``bench/out/<name>.json`` plus ``summary.md``.

Each ``bench/bench_<area>.py`` exposes ``run() -> dict``: JSON-serializable results with a
``"summary"`` list of human-readable lines. Ratios are measured within one run, against a
baseline timed in the same process, because these machines are shared and noisy.
"""

from __future__ import annotations

import argparse
import importlib
import json
import pkgutil
import sys
import traceback
from pathlib import Path

import bench


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m bench", description=__doc__)
    parser.add_argument("--out", type=Path, default=Path("bench/out"))
    parser.add_argument("names", nargs="*", help="run only these areas (e.g. fmus estimator)")
    args = parser.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    modules = sorted(m.name for m in pkgutil.iter_modules(bench.__path__) if m.name.startswith("bench_"))
    if args.names:
        modules = [m for m in modules if m.removeprefix("bench_") in args.names]
    lines, failed = ["# Benchmark summary", ""], 0
    for name in modules:
        print(f"== {name}", flush=True)
        try:
            result = importlib.import_module(f"bench.{name}").run()
        except Exception:  # one broken benchmark must not hide the others' numbers
            failed += 1
            text = traceback.format_exc()
            print(text, file=sys.stderr)
            result = {"error": text, "summary": [f"FAILED: {text.splitlines()[-1]}"]}
        (args.out / f"{name}.json").write_text(json.dumps(result, indent=2))
        lines += [f"## {name.removeprefix('bench_')}", "", *[f"- {s}" for s in result.get("summary", [])], ""]
        for s in result.get("summary", []):
            print(f"  {s}")
    (args.out / "summary.md").write_text("\n".join(lines))
    print(f"wrote {args.out}/summary.md")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
