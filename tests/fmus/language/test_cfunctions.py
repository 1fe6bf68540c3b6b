"""Functions translated to C (fmus/cfunctions.py): the runtime caps, FMI 3 and Model Exchange, refusals."""

from __future__ import annotations

import numpy as np
import pytest
from fmpy import simulate_fmu
from fmpy.fmi1 import FMICallException

from fmus import ModelError, build
from fmus.cfunctions import DEPTH_CAP, WHILE_CAP
from tests.fmus.drive import Driven, simulate_cs, simulate_me
from tests.fmus.language.cases import EXPECTED, all_cases

CASES = {c.model: c for c in all_cases()}


def _line(case, text: str, after: str) -> int:
    """Line of the first ``text`` after the line holding ``after``."""
    lines = case.path.read_text().splitlines()
    start = next(i for i, line in enumerate(lines) if after in line)
    return next(i for i, line in enumerate(lines[start:], start + 1) if text in line)


def _fails_from(path, stop: float) -> str:
    """The message of the FMU's failing Co-Simulation step, which must be the one reaching ``stop``."""
    log: list = []
    d = Driven(path, "cs", log=log)
    h = 1 / 37
    with pytest.raises(FMICallException) as info:
        for k in range(80):
            d.fmu.doStep(k * h, h)
    assert info.value.status == 3  # fmi2Error / fmi3Error
    assert k * h < stop <= (k + 1) * h + 1e-12
    return log[-1][1]


@pytest.mark.parametrize("fmi", [2, 3])
def test_a_loop_beyond_the_cap_is_an_fmi_error_naming_its_line(tmp_path, fmi):
    case = CASES["Ch12.CountToCap"]  # 2e6 (t - 0.5) iterations: the cap is passed just after t = 1
    message = _fails_from(build([case.path], case.model, tmp_path, fmi_version=fmi), 1.0 + 1e-9)
    where = f"{case.path}:{_line(case, 'while n < u loop', 'function countTo')}:"
    assert where in message and f"did not end within {WHILE_CAP} iterations" in message, message


def test_recursion_beyond_the_depth_cap_is_an_fmi_error(tmp_path):
    source = tmp_path / "deep.mo"
    source.write_text("""package Deep
  function down "recursion one level per unit of u"
    input Real u;
    output Real y;
  algorithm
    y := if u > 0 then down(u - 1) else 0;
  end down;
  model Model
    Real y;
  equation
    y = down(10 * time) + time;
  end Model;
end Deep;
""")
    path = build([source], "Deep.Model", tmp_path)
    log: list = []
    d = Driven(path, "cs", log=log)
    stop = (DEPTH_CAP + 5) / 10  # beyond this time, more than DEPTH_CAP nested calls
    with pytest.raises(FMICallException):
        for k in range(400):
            d.fmu.doStep(k * stop / 200, stop / 200)
    assert k * stop / 200 >= DEPTH_CAP / 10 - stop / 200
    assert f"{source}:2: Deep.down called deeper than {DEPTH_CAP} levels" in log[-1][1], log[-1][1]


def test_an_index_out_of_range_at_run_time_is_an_fmi_error_naming_its_line(tmp_path):
    case = CASES["Ch12.IndexAtRunTime"]  # from t = 1.1 on, the loop reads v[6]
    message = _fails_from(build([case.path], case.model, tmp_path), 1.1)
    where = f"{case.path}:{_line(case, 'while v[k] <= x loop', 'function firstAbove')}:"
    assert where in message and "index 6 out of range 1:5" in message, message


def test_a_violated_assert_in_a_c_function_is_an_fmi_error_with_its_message(tmp_path):
    case = CASES["Ch12.AssertInFunction"]  # root(1.2 - time)
    message = _fails_from(build([case.path], case.model, tmp_path), 1.2)
    where = f"{case.path}:{_line(case, 'assert(x >= 0', 'function root')}:"
    assert where in message and "root needs x >= 0" in message, message


def test_an_array_output_left_partly_unassigned_fails_the_call(tmp_path):
    source = tmp_path / "unset.mo"
    source.write_text("""package U
  function half "assigns w[2] only for u < 0.8"
    input Real u;
    output Real w[2];
  protected
    Real n = 0;
  algorithm
    while n < u loop
      n := n + 0.25;
    end while;
    w[1] := n;
    if u < 0.8 then
      w[2] := 2 * n;
    end if;
  end half;
  model Model
    Real w[2];
  equation
    w = half(time);
  end Model;
end U;
""")
    message = _fails_from(build([source], "U.Model", tmp_path), 0.8)
    assert f"{source}:4: U.half ended without assigning every element of 'w'" in message, message


@pytest.mark.parametrize("model", ["Ch12.LoopInDerivative", "Ch12.Recursion", "Ch11.WhileOnVariable"])
def test_fmi3_and_model_exchange(tmp_path, model):
    case, expect = CASES[model], EXPECTED[model]
    name = next(iter(expect.outputs))
    fmu3 = build([case.path], case.model, tmp_path / "3", fmi_version=3)
    result = simulate_fmu(fmu3, fmi_type="CoSimulation", stop_time=1.0, output_interval=1 / 37, output=[name])
    assert np.allclose(result[name], expect.outputs[name](result["time"]), rtol=1e-6, atol=1e-6)
    if model == "Ch12.LoopInDerivative":  # the only one with a state: the integrator calls the C code
        fmu2 = build([case.path], case.model, tmp_path / "2", fmi_version=2)
        t, y = simulate_me(fmu2, 1.0, [name])
        assert np.allclose(y[:, 0], expect.outputs[name](t), rtol=1e-6)
        me3 = simulate_fmu(fmu3, fmi_type="ModelExchange", stop_time=1.0, relative_tolerance=1e-8, output=[name])
        assert np.allclose(me3[name], expect.outputs[name](me3["time"]), rtol=1e-6)


def test_what_c_cannot_translate_is_refused_where_it_is_written(tmp_path):
    source = tmp_path / "arrays.mo"
    source.write_text("""package A
  function ramp "a recursive function of an array whose size is an input's value: known only at run time"
    input Integer n;
    output Real w[n];
  algorithm
    if n > 0 then
      w[1:n - 1] := ramp(n - 1);
      w[n] := n;
    end if;
  end ramp;
  model Model
    Real w[2];
  equation
    w = ramp(2);
  end Model;
  function fib
    input Integer n;
    output Integer f;
  algorithm
    f := if n < 2 then n else fib(n - 1) + fib(n - 2);
  end fib;
  model ThreeResults
    Real a;
    Real b;
    Real c;
  equation
    (a, b, c) = fib(3);
  end ThreeResults;
  function total
    input Real v[:];
    input Integer k = 1;
    output Real s;
  algorithm
    s := if k > size(v, 1) then 0 else v[k] + total(v, k + 1);
  end total;
  model SizeByParameter "the flat model would know it, the call's translation does not"
    parameter Integer n = 2;
    Real x[n] = {time, 1};
    Real y;
  equation
    y = total(x);
  end SizeByParameter;
  model Unused "refusals in what the model does not use do not matter"
    Real y = time;
  end Unused;
end A;
""")
    with pytest.raises(ModelError) as info:
        build([source], "A.Model", tmp_path)
    assert (info.value.file, info.value.line) == (str(source), 4)
    assert "only sizes known at translation time" in info.value.message
    with pytest.raises(ModelError, match="3 results of 'A.fib', which has 1 outputs") as info:
        build([source], "A.ThreeResults", tmp_path)
    line = source.read_text().splitlines().index("    (a, b, c) = fib(3);") + 1
    assert (info.value.file, info.value.line) == (str(source), line)
    with pytest.raises(ModelError, match="size of the argument for input 'v' of 'A.total' is not known") as info:
        build([source], "A.SizeByParameter", tmp_path)
    line = source.read_text().splitlines().index("    y = total(x);") + 1
    assert (info.value.file, info.value.line) == (str(source), line)
    assert build([source], "A.Unused", tmp_path).exists()


_SLICES = """package S
  function twice
    input Real x[2];
    output Real y[2];
  algorithm
    y := 2 * x;
  end twice;
  function head "twice v[1:n] plus twice v[n + 1:4]: two elements each, as w and twice need, for n = 2"
    input Real v[4];
    input Integer n;
    output Real w[2];
  algorithm
    w[1] := 0; // an element assigned: the function is translated to C
    w := twice(v[n + 1:4]);
    w := v[1:n] * 2 + w;
  end head;
  function place "u and 2 u at i and i + 1 of a vector of zeros"
    input Real u;
    input Integer i;
    output Real w[4];
  algorithm
    w := {0, 0, 0, 0};
    w[i:i + 1] := {u, 2 * u};
  end place;
  model Fits
    Real w[2];
    Real p[4];
  equation
    w = head({1, time, 3, 4 * time}, 2);
    p = place(time, if time < 0.5 then 1 else 3);
  end Fits;
  model TooLong "from t = 0.5 on, v[4:4] where twice takes two elements (noEvent: no mode fails)"
    Real w[2];
  equation
    w = head({1, time, 3, 4}, noEvent(if time < 0.5 then 2 else 3));
  end TooLong;
  model OutOfRange "from t = 0.5 on, w[4:5] of a w of four elements"
    Real p[4];
  equation
    p = place(time, noEvent(if time < 0.5 then 1 else 4));
  end OutOfRange;
end S;
"""


def test_slices_with_run_time_bounds_are_read_and_assigned(tmp_path):
    source = tmp_path / "slices.mo"
    source.write_text(_SLICES)
    names = ["w[1]", "w[2]", *(f"p[{k}]" for k in range(1, 5))]
    t, y = simulate_cs(build([source], "S.Fits", tmp_path), 1.0, 1 / 37, names)
    late = t >= 0.5
    want = np.column_stack([8 + 0 * t, 10 * t, np.where(late, 0, t), np.where(late, 0, 2 * t),
                            np.where(late, t, 0), np.where(late, 2 * t, 0)])
    assert np.allclose(y, want, rtol=1e-12, atol=1e-12)


def test_a_run_time_slice_of_the_wrong_length_or_out_of_range_is_an_fmi_error_naming_its_line(tmp_path):
    source = tmp_path / "slices.mo"
    source.write_text(_SLICES)
    lines = _SLICES.splitlines()
    message = _fails_from(build([source], "S.TooLong", tmp_path / "long"), 0.5)
    where = f"{source}:{lines.index('    w := twice(v[n + 1:4]);') + 1}: v in S.head"
    assert where in message and "slice 4:4 has 1 element(s), where 2 are needed" in message, message
    message = _fails_from(build([source], "S.OutOfRange", tmp_path / "range"), 0.5)
    where = f"{source}:{lines.index('    w[i:i + 1] := {u, 2 * u};') + 1}: w in S.place"
    assert where in message and "index 5 out of range 1:4" in message, message


@pytest.mark.parametrize("fmi", [2, 3])
def test_a_warning_assert_in_a_c_function_is_logged_once_and_the_run_goes_on(tmp_path, fmi):
    case = CASES["Ch12.WarningAssert"]  # count(10 t) warns from t = 0.5 on (u >= 5)
    log: list = []
    d = Driven(build([case.path], case.model, tmp_path, fmi_version=fmi), "cs", log=log)
    h, y = 1 / 37, []
    for k in range(37):
        warned = [m for s, m in log if s == 1]
        assert len(warned) == (k * h >= 0.5), (k, warned)  # logged at the step that reaches u = 5, then never
        d.fmu.doStep(k * h, h)
        y.append(d.get(["y"])[0])
    d.free()
    assert np.array_equal(y, np.ceil(10 * h * np.arange(1, 38)))
    where = f"{case.path}:{_line(case, 'assert(u < 5', 'function count')}:"
    assert where in warned[0] and "assert failed in Ch12.WarningAssert.count: large u" in warned[0], warned[0]


@pytest.mark.parametrize(("statement", "line"), [("s := sum(v[1:n]);", 10), ("w[1:n] := v[1:n];", 10)])
def test_a_run_time_slice_whose_size_nothing_gives_is_refused_where_it_is_written(tmp_path, statement, line):
    source = tmp_path / "unsized.mo"
    source.write_text(f"""package R
  function f
    input Real v[4];
    input Integer n;
    output Real s;
  protected
    Real w[4] = v;
  algorithm
    w[2] := 0; // an element assigned: the function is translated to C
    {statement}
    s := w[1];
  end f;
  model Model
    Real y = f({{1, 2, 3, time}}, 2);
  end Model;
end R;
""")
    with pytest.raises(ModelError, match="bounds are not known at translation time, where its size is not") as info:
        build([source], "R.Model", tmp_path)
    assert (info.value.file, info.value.line) == (str(source), line)
