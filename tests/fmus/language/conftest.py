"""Build the language suite's models once per session (FMI 2)."""

from __future__ import annotations

import pytest

from fmus import ModelError, build


@pytest.fixture(scope="session")
def compiled(tmp_path_factory):
    """``compiled(case)`` → the FMU path, or the ModelError the build raised (cached)."""
    cache: dict[str, object] = {}
    root = tmp_path_factory.mktemp("language")

    def get(case):
        if case.model not in cache:
            try:
                cache[case.model] = build([case.path], case.model, root / case.model.replace(".", "_"))
            except ModelError as exc:
                cache[case.model] = exc
        return cache[case.model]

    return get
