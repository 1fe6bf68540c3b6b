"""Random mutations of the library never end in a traceback or a hang (see tests/fmus/fuzz.py)."""

from __future__ import annotations

import os

from tests.fmus.fuzz import campaign

COUNT = int(os.environ.get("FUZZ_COUNT", "40"))  # `python -m tests.fmus.fuzz --count N` for longer runs


def test_mutants_are_built_or_refused_with_file_and_line(tmp_path):
    outcomes = campaign(COUNT, seed=20261215, workdir=tmp_path)
    bad = [f"{o.file}: {o.mutation}: status {o.status}: {o.stderr[-600:]}" for o in outcomes if not o.acceptable]
    assert not bad, "\n".join(bad)
    assert sum(o.status == 2 for o in outcomes) >= COUNT // 2  # most edits break the model: refusals were exercised
