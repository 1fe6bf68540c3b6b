"""Session fixtures: the compiler's test models, built once into FMUs (FMI 2 and 3)."""

from __future__ import annotations

from pathlib import Path

import pytest

from fmus import build

MODELS = Path(__file__).parent / "models"


@pytest.fixture(scope="session")
def fmu(tmp_path_factory):
    """``fmu("Loops.Gear", fmi=2)`` → path of the built FMU (cached per session)."""
    cache: dict[tuple[str, int], Path] = {}
    root = tmp_path_factory.mktemp("fmus")

    def get(model: str, fmi: int = 2) -> Path:
        if (model, fmi) not in cache:
            source = MODELS / f"{model.split('.')[0]}.mo"
            cache[model, fmi] = build([source], model, root / f"fmi{fmi}", fmi_version=fmi)
        return cache[model, fmi]

    return get
