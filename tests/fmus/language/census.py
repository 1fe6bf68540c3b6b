"""Count per specification chapter what the compiler builds and refuses (``python -m tests.fmus.language.census``).

Builds every case of the suite once and prints a Markdown table: valid models built,
valid models still refused, invalid models refused, invalid models still accepted. Whether a
built model computes the right thing is what ``test_language.py`` checks.
"""

from __future__ import annotations

import sys
import tempfile
from collections import Counter
from pathlib import Path

from tqdm import tqdm

from fmus import ModelError, build
from tests.fmus.language.cases import all_cases

CHAPTERS = {3: "operators and expressions", 4: "classes, types, declarations", 5: "scoping, lookup, imports",
            7: "inheritance, modification, redeclaration", 8: "equations (for, if, when, assert)",
            9: "connectors and connections", 10: "arrays", 11: "statements, algorithm sections", 12: "functions"}


def census() -> dict[int, Counter]:
    """Outcome counts per chapter: built/refused for valid, refused/accepted for invalid models."""
    counts: dict[int, Counter] = {}
    with tempfile.TemporaryDirectory() as tmp:
        for case in tqdm(all_cases(), desc="language cases"):
            try:
                build([case.path], case.model, Path(tmp))
                built = True
            except ModelError:
                built = False
            valid = case.kind in ("valid", "unsupported")
            key = ("valid built" if built else "valid refused") if valid else \
                ("invalid accepted" if built else "invalid refused")
            counts.setdefault(case.chapter, Counter())[key] += 1
    return counts


def main() -> int:
    counts = census()
    columns = ["valid built", "valid refused", "invalid refused", "invalid accepted"]
    print("| chapter | " + " | ".join(columns) + " |")
    print("|---|" + "---|" * len(columns))
    for chapter in sorted(counts):
        print(f"| {chapter} {CHAPTERS.get(chapter, '')} | " + " | ".join(str(counts[chapter][c]) for c in columns) + " |")
    total = sum(counts.values(), Counter())
    print("| all | " + " | ".join(str(total[c]) for c in columns) + " |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
