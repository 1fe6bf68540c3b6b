"""The language suite (see cases.py): valid models simulate to their analytic result,
invalid ones are refused at the marked line, no build leaves a partial FMU behind."""

from __future__ import annotations

import numpy as np
import pytest

from fmus import ModelError
from tests.fmus.drive import simulate_cs
from tests.fmus.language.cases import EXPECTED, all_cases

CASES = all_cases()
VALID = [c for c in CASES if c.kind == "valid"]
REFUSED = [c for c in CASES if c.kind in ("invalid", "unsupported")]
GAPS = [c for c in CASES if c.kind == "invalid-accepted"]


def test_every_valid_case_has_an_expected_result():
    assert sorted(c.model for c in VALID if c.model not in EXPECTED) == []
    assert sorted(set(EXPECTED) - {c.model for c in VALID}) == []


@pytest.mark.parametrize("case", VALID, ids=lambda c: c.model)
def test_valid_model_matches_its_analytic_result(compiled, case):
    fmu = compiled(case)
    assert not isinstance(fmu, ModelError), f"refused: {fmu}"
    expect = EXPECTED[case.model]
    names = list(expect.outputs)
    steps = round(37 * expect.t_end)
    t, y = simulate_cs(fmu, steps / 37, 1 / 37, names, start_values=expect.start)
    for k, name in enumerate(names):
        want = np.broadcast_to(expect.outputs[name](t), t.shape)
        err = np.abs(y[:, k] - want)
        assert np.all(err <= expect.tol * (1 + np.abs(want))), \
            f"{name}: max error {err.max():.3g} at t = {t[err.argmax()]:.4g}"


@pytest.mark.parametrize("case", REFUSED, ids=lambda c: c.model)
def test_refused_at_the_marked_line(compiled, case):
    result = compiled(case)
    assert isinstance(result, ModelError), f"{case.kind} model was built"
    assert (result.file, result.line) == (str(case.path), case.line), str(result)
    assert case.words.lower() in result.message.lower(), str(result)
    assert not list(case.path.parent.glob("*.fmu"))


@pytest.mark.parametrize("case", GAPS, ids=lambda c: c.model)
@pytest.mark.xfail(strict=True, reason="invalid Modelica the compiler still accepts (see the marker)")
def test_known_gap_is_refused(compiled, case):
    assert isinstance(compiled(case), ModelError)
