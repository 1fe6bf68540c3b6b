"""Mutation fuzzing of the compiler on the platform library (test helper and CLI).

Each mutant is the library with one file changed by one random edit: a token deleted, an
operator swapped, a reference renamed, or a block left unbalanced. The compiler must then
either build the FMU or refuse with ``file:line: message`` and exit status 2 — never a
traceback, never a hang.

``python -m tests.fmus.fuzz --count 300`` runs a longer campaign than the test does.
"""

from __future__ import annotations

import argparse
import contextlib
import io
import re
import shutil
import signal
import sys
import tempfile
import traceback
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from fmus.__main__ import main

LIBRARY = Path(__file__).parents[2] / "modelica" / "StabilizedPlatform"
MODEL = "StabilizedPlatform.Systems.PitchAxis"
_TOKEN = re.compile(r'"(?:[^"\\]|\\.)*"|//[^\n]*|/\*.*?\*/|\d+(?:\.\d*)?(?:[eE][-+]?\d+)?|\w+|:=|==|<>|<=|>=|\.\*|\S',
                    re.S)
_SWAPS = {"+": "-", "-": "+", "*": "/", "/": "*", "<": ">", ">": "<", "<=": ">=", ">=": "<=", "=": ":=",
          ":=": "=", "(": "[", ")": "]", "{": "(", "}": ")", ",": ";", ";": ",", "and": "or", "or": "and"}
_KEYWORDS = frozenset("""algorithm and annotation block connect connector constant der discrete each else
elseif end equation extends false final flow for function if in initial input loop model not or output
package parameter partial protected public record then true type when within""".split())
_ERROR = re.compile(r"^\S+\.mo:[1-9]\d*: \S")


@dataclass(frozen=True)
class Outcome:
    """What happened to one mutant."""

    file: str
    mutation: str
    status: int
    stderr: str

    @property
    def acceptable(self) -> bool:
        """Built (status 0), or refused with one ``file:line: message`` (status 2)."""
        return self.status == 0 or (self.status == 2 and bool(_ERROR.match(self.stderr)))


def used_files(library: Path = LIBRARY, model: str = MODEL) -> list[Path]:
    """The library files ``model`` reaches through the class names it mentions (transitively)."""
    files = {p.stem: p for p in library.rglob("*.mo") if p.name != "package.mo"}
    todo, seen = [model.split(".")[-1]], set()
    while todo:
        name = todo.pop()
        if name in seen or name not in files:
            continue
        seen.add(name)
        todo += [w for w in re.findall(r"\w+", files[name].read_text()) if w in files]
    return sorted(files[n] for n in seen)


def mutate(text: str, rng: np.random.Generator) -> tuple[str, str]:
    """One random edit of ``text``; returns the new text and what was done."""
    tokens = [m for m in _TOKEN.finditer(text) if not m.group().startswith(("//", "/*", '"'))]
    kind = rng.choice(["delete", "swap", "rename", "unbalance"])
    if kind == "swap":
        candidates = [m for m in tokens if m.group() in _SWAPS]
        if candidates:
            m = candidates[rng.integers(len(candidates))]
            new = _SWAPS[m.group()]
            return text[: m.start()] + new + text[m.end():], f"swap {m.group()!r} -> {new!r} at offset {m.start()}"
        kind = "delete"
    if kind == "rename":
        words = [m for m in tokens if re.fullmatch(r"[A-Za-z_]\w*", m.group()) and m.group() not in _KEYWORDS]
        if words:
            m = words[rng.integers(len(words))]
            other = words[rng.integers(len(words))].group()
            new = other if other != m.group() and rng.random() < 0.5 else m.group() + "_x"
            return text[: m.start()] + new + text[m.end():], f"rename {m.group()!r} -> {new!r} at offset {m.start()}"
        kind = "delete"
    if kind == "unbalance":
        ends = [m for m in re.finditer(r"^\s*end \w+;\s*$|^\s*end (?:for|if|when);\s*$", text, re.M)]
        if ends and rng.random() < 0.5:
            m = ends[rng.integers(len(ends))]
            return text[: m.start()] + text[m.end():], f"delete {m.group().strip()!r}"
        brackets = [m for m in tokens if m.group() in "()[]{}"]
        if brackets:
            m = brackets[rng.integers(len(brackets))]
            return text[: m.start()] + text[m.end():], f"delete bracket {m.group()!r} at offset {m.start()}"
    m = tokens[rng.integers(len(tokens))]
    return text[: m.start()] + text[m.end():], f"delete {m.group()!r} at offset {m.start()}"


class _Timeout(Exception):
    pass


def _alarm(signum, frame):
    raise _Timeout


def run_mutant(root: Path, file: Path, text: str, seconds: int = 60) -> tuple[int, str]:
    """Write ``text`` over ``file`` (inside the copy ``root``), build, return (status, stderr)."""
    file.write_text(text)
    stderr = io.StringIO()
    previous = signal.signal(signal.SIGALRM, _alarm)
    signal.alarm(seconds)
    try:
        with contextlib.redirect_stderr(stderr), contextlib.redirect_stdout(io.StringIO()):
            status = main(["build", str(root), "--model", MODEL, "--out", str(root.parent / "out")])
    except _Timeout:
        status, stderr = -1, io.StringIO(f"no answer within {seconds} s (hang)")
    except Exception:  # noqa: BLE001 -- a traceback is exactly what the fuzzer looks for
        status, stderr = -2, io.StringIO(traceback.format_exc())
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, previous)
    return status, stderr.getvalue().strip()


def campaign(count: int, seed: int, workdir: Path, progress: bool = False) -> list[Outcome]:
    """``count`` mutants of the files ``MODEL`` uses, each built once in ``workdir``."""
    rng = np.random.default_rng(seed)
    root = workdir / LIBRARY.name
    shutil.copytree(LIBRARY, root)
    files = [root / p.relative_to(LIBRARY) for p in used_files()]
    originals = {f: f.read_text() for f in files}
    outcomes = []
    iterator = range(count)
    if progress:
        from tqdm import tqdm
        iterator = tqdm(iterator, desc="mutants")
    for _ in iterator:
        file = files[rng.integers(len(files))]
        text, what = mutate(originals[file], rng)
        status, stderr = run_mutant(root, file, text)
        file.write_text(originals[file])
        outcomes.append(Outcome(str(file.relative_to(root)), what, status, stderr))
    return outcomes


def _cli() -> int:
    parser = argparse.ArgumentParser(prog="python -m tests.fmus.fuzz", description=__doc__.splitlines()[0])
    parser.add_argument("--count", type=int, default=200)
    parser.add_argument("--seed", type=int, default=1)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        outcomes = campaign(args.count, args.seed, Path(tmp), progress=True)
    bad = [o for o in outcomes if not o.acceptable]
    built = sum(o.status == 0 for o in outcomes)
    print(f"{len(outcomes)} mutants: {built} built, {len(outcomes) - built - len(bad)} refused with file:line, "
          f"{len(bad)} unacceptable")
    for o in bad:
        print(f"  {o.file}: {o.mutation}: status {o.status}: {' | '.join(o.stderr.splitlines()[-3:])[:400]}")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(_cli())
