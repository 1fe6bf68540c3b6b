"""assert at runtime: an error-level violation is an FMI error naming file:line, a warning logs and goes on."""

from __future__ import annotations

import math

import numpy as np
import pytest
from fmpy import simulate_fmu
from fmpy.fmi1 import FMICallException

from tests.fmus.drive import Driven
from tests.fmus.language.cases import all_cases

CASES = {c.model: c for c in all_cases()}


def _line(case, text: str) -> int:
    return next(i for i, line in enumerate(case.path.read_text().splitlines(), 1) if text in line)


def _run_cs(path, fmi_log):
    d = Driven(path, "cs", tolerance=1e-10, log=fmi_log)
    for k in range(37):
        d.fmu.doStep(k / 37, 1 / 37)
    return d


@pytest.mark.parametrize("fmi", [2, 3])
def test_error_assert_fails_the_step_that_crosses_it(tmp_path, fmi):
    from fmus import build
    case = CASES["Ch08.AssertFails"]
    path = build([case.path], case.model, tmp_path, fmi_version=fmi)
    log: list = []
    with pytest.raises(FMICallException) as info:
        _run_cs(path, log)
    assert info.value.status == 3  # fmi2Error / fmi3Error
    status, message = log[-1]
    assert status == 3
    assert f"{case.path}:{_line(case, 'x fell below one half')}: x fell below one half" in message
    t_fail = float(message.split("t=")[1].split(":")[0])
    assert math.log(2) < t_fail <= math.log(2) + 1 / 37  # the first accepted point past x = 0.5


def test_warning_assert_logs_once_and_the_run_goes_on(compiled):
    case = CASES["Ch08.AssertWarning"]
    log: list = []
    d = _run_cs(compiled(case), log)
    assert d.get(["x"])[0] == pytest.approx(math.exp(-1), rel=1e-8)
    d.free()
    warnings = [m for s, m in log if s == 1]
    assert len(warnings) == 1 and f"{case.path}:{_line(case, 'x below one half')}" in warnings[0]


def test_model_exchange_reports_the_assert_at_a_completed_step(compiled):
    """fmpy's own ME loop (CVode, completedIntegratorStep) stops at the violated assert."""
    fmu = compiled(CASES["Ch08.AssertFails"])
    with pytest.raises(Exception, match="fmi2CompletedIntegratorStep"):
        simulate_fmu(fmu, fmi_type="ModelExchange", stop_time=1.0, output_interval=0.01)
    result = simulate_fmu(compiled(CASES["Ch08.AssertOk"]), fmi_type="ModelExchange", stop_time=1.0)
    assert np.allclose(result["x"], np.exp(-result["time"]), rtol=1e-3)
