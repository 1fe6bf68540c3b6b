"""``python -m fmus``: build FMUs from Modelica, or check a model's structure.

Errors print one line, ``file:line: message``, and exit with status 2.
"""

from __future__ import annotations

import argparse
import hashlib
import logging
import sys
import tomllib
from pathlib import Path

from fmus.api import build, check
from fmus.errors import BuildError, ModelError

_COMPILER_FILES = sorted(Path(__file__).parent.glob("*.py")) + sorted((Path(__file__).parent / "runtime").glob("*.[ch]"))


def _inputs_digest(paths: list[Path], model: str, fmi: int) -> str:
    """Hash of everything a build reads: sources, compiler, options (for incremental builds)."""
    digest = hashlib.sha256(f"{model}|{fmi}".encode())
    files = []
    for path in paths:
        files += sorted(path.rglob("*")) if path.is_dir() else [path]
    for file in files + _COMPILER_FILES:
        if file.is_file():
            digest.update(str(file).encode())
            digest.update(file.read_bytes())
    return digest.hexdigest()


def _build_all(config: Path, out: Path, fmi: int) -> int:
    try:
        entries = tomllib.loads(config.read_text())["fmu"]
    except (OSError, KeyError, tomllib.TOMLDecodeError) as exc:
        print(f"{config}: cannot read the export list: {exc}", file=sys.stderr)
        return 2
    failed = 0
    for entry in entries:
        paths = [Path(p) for p in ([entry["path"]] if isinstance(entry["path"], str) else entry["path"])]
        name = entry["model"].split(".")[-1]
        stamp = out / f".{name}.fmi{fmi}.sha256"
        digest = _inputs_digest(paths, entry["model"], fmi)
        if (out / f"{name}.fmu").exists() and stamp.exists() and stamp.read_text() == digest:
            print(f"up to date: {out / name}.fmu")
            continue
        try:
            target = build(paths, entry["model"], out, fmi_version=fmi)
        except (ModelError, BuildError) as exc:
            print(exc, file=sys.stderr)
            failed += 1
            continue
        stamp.write_text(digest)
        print(f"built: {target}")
    return 2 if failed else 0


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m fmus", description="Modelica → FMU compiler")
    sub = parser.add_subparsers(dest="command", required=True)
    b = sub.add_parser("build", help="compile a model into DIR/<Name>.fmu")
    b.add_argument("paths", nargs="+", type=Path, help=".mo files or library folders with package.mo")
    b.add_argument("--model", required=True, help="qualified model name, e.g. Lib.Systems.PitchAxis")
    b.add_argument("--out", type=Path, default=Path("."), help="output folder (default: current)")
    b.add_argument("--fmi", type=int, choices=(2, 3), default=2, help="FMI version (default 2)")
    c = sub.add_parser("check", help="parse, flatten, causalize and report the structure")
    c.add_argument("paths", nargs="+", type=Path)
    c.add_argument("--model", required=True)
    a = sub.add_parser("build-all", help="build every model of an export list (incremental)")
    a.add_argument("--config", type=Path, default=Path("fmus/exports.toml"))
    a.add_argument("--out", type=Path, default=Path("fmus/build"))
    a.add_argument("--fmi", type=int, choices=(2, 3), default=2)
    parser.add_argument("-v", "--verbose", action="store_true", help="log progress")
    args = parser.parse_args(argv)
    logging.basicConfig(level=logging.INFO if args.verbose else logging.WARNING, format="%(message)s")
    try:
        if args.command == "build":
            print(build(args.paths, args.model, args.out, fmi_version=args.fmi))
        elif args.command == "check":
            print(check(args.paths, args.model).report())
        else:
            args.out.mkdir(parents=True, exist_ok=True)
            return _build_all(args.config, args.out, args.fmi)
    except (ModelError, BuildError) as exc:
        print(exc, file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
