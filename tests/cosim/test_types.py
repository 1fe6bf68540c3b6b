"""Every FMI type through connections, start values (``--set``), events and the recorder, with the
Feedthrough test FMUs (FMI 2: Real, Integer, Boolean, String, Enumeration; FMI 3: all 14 types)."""

from __future__ import annotations

import numpy as np
import pytest

import cosim
from cosim import ScenarioError, SlaveError
from cosim.cli import main
from cosim.slaves.base import Slave
from cosim.variables import Variable

from .cfmu import _TYPES3

VALUES = {"Float64": 1.5, "Float32": 0.25, "Int8": -100, "UInt8": 200, "Int16": -30000, "UInt16": 60000,
          "Int32": -2**31, "UInt32": 2**32 - 1, "Int64": -2**53, "UInt64": 2**53, "Boolean": True,
          "String": "héllo", "Binary": "00ff10", "Enumeration": "blue"}
FMI2 = ["Float64", "Int32", "Boolean", "String", "Enumeration"]   # as Real, Integer, Boolean, String, Enumeration
EXPECTED = {**VALUES, "Boolean": 1.0, "Enumeration": 3.0}


class Probe(Slave):
    """Keeps the last String and Binary values it receives: a connection into a slave that is no FMU."""

    def __init__(self, name: str = "probe") -> None:
        super().__init__(name)
        self.values = {"s": "", "b": b""}
        self._vars = {"s": Variable("s", "String", "input", "discrete", "", fmi_type="String"),
                      "b": Variable("b", "Binary", "input", "discrete", b"", fmi_type="Binary")}

    variables = property(lambda self: self._vars)
    feedthrough_inputs = lambda self: frozenset()  # noqa: E731
    setup = initialize = lambda self, *a: None  # noqa: E731
    do_step = lambda self, t, dt: True  # noqa: E731
    get = lambda self, n: self.values[n]  # noqa: E731

    def set(self, name, value):
        self.values[name] = value


def scenario(fmu, types, values, **extra):
    return {"experiment": {"stop_time": 0.3, "step_size": 0.1},
            "slaves": {"a": {"fmu": str(fmu), "parameters": {f"{t}_input": values[t] for t in types}},
                       "b": {"fmu": str(fmu)}, **extra.pop("slaves", {})},
            "connections": [{"from": f"a.{t}_output", "to": f"b.{t}_input"} for t in types] + extra.pop("connections", []),
            "outputs": {"variables": [f"b.{t}_output" for t in types]}, **extra}


@pytest.mark.parametrize("fmi, types", [("", FMI2), ("3", _TYPES3)])
def test_every_type_through_start_values_connections_and_the_recorder(cfmus, fmi, types):
    probe = Probe()
    extra = {"slaves": {"probe": {"instance": probe}},
             "connections": [{"from": "b.String_output", "to": "probe.s"}]
             + ([{"from": "b.Binary_output", "to": "probe.b"}] if "Binary" in types else [])}
    r = cosim.simulate(scenario(cfmus["Feedthrough" + fmi], types, VALUES, **extra), progress=False)
    for t in types:
        if t not in ("String", "Binary"):
            assert r[f"b.{t}_output"][-1] == EXPECTED[t], t  # exact: 2**53 and 2**32 - 1 survive
    assert probe.values["s"] == "héllo"
    assert list(r["b.String_output"]) == ["héllo"] * len(r)   # recorded as they are
    if "Binary" in types:
        assert probe.values["b"] == bytes.fromhex("00ff10")
        assert list(r["b.Binary_output"]) == [bytes.fromhex("00ff10")] * len(r)
    assert r.meta[r.names.index("b.Int32_output" if fmi else "b.Int32_output")]["type"] == "Integer"


def test_csv_writes_integers_as_integers(cfmus, tmp_path):
    r = cosim.simulate(scenario(cfmus["Feedthrough3"], ["UInt64", "Boolean"], VALUES), progress=False)
    line = r.to_csv(tmp_path / "r.csv").read_text().splitlines()[-1]
    assert line == f"0.3,{2**53},1"


def test_widening_connections_convert_and_narrowing_ones_are_checked(cfmus):
    f2, f3 = cfmus["Feedthrough"], cfmus["Feedthrough3"]
    sc = {"experiment": {"stop_time": 0.2, "step_size": 0.1},
          "slaves": {"a": {"fmu": str(f3), "parameters": {"Int16_input": -7, "Float64_input": 4.0, "Boolean_input": True}},
                     "b": {"fmu": str(f2)}, "c": {"fmu": str(f3)}},
          "connections": [{"from": "a.Int16_output", "to": "b.Int32_input"},      # Int16 -> Integer: wider
                          {"from": "b.Int32_output", "to": "c.Int64_input"},      # Integer -> Int64: wider
                          {"from": "a.Float64_output", "to": "c.Int8_input"},     # checked: 4.0 is whole
                          {"from": "a.Boolean_output", "to": "c.Float64_input"}],  # 0/1
          "outputs": {"variables": ["c.Int64_output", "c.Int8_output", "c.Float64_output"]}}
    r = cosim.simulate(sc, progress=False)
    assert (r["c.Int64_output"][-1], r["c.Int8_output"][-1], r["c.Float64_output"][-1]) == (-7, 4, 1.0)
    sc["slaves"]["a"]["parameters"]["Float64_input"] = 4.5
    with pytest.raises(SlaveError, match=r"connection a.Float64_output -> c.Int8_input: 4.5 is not a whole number"):
        cosim.simulate(sc, progress=False)


def test_lossy_connections_and_values_are_clear_errors(cfmus, tmp_path):
    f3 = str(cfmus["Feedthrough3"])
    bad = scenario(f3, ["Float64"], VALUES)
    bad["connections"] = [{"from": "a.String_output", "to": "b.Float64_input"}]
    with pytest.raises(ScenarioError, match="type mismatch: 'a.String_output' is String, 'b.Float64_input' is Float64"):
        cosim.simulate(bad, progress=False)
    for name, value, message in [("Int8_input", 300, r"300 is outside the range of Int8 \[-128, 127\]"),
                                 ("UInt16_input", 2.5, "2.5 is not a whole number"),
                                 ("Enumeration_input", "purple", "items: red = 1, green = 2, blue = 3"),
                                 ("Boolean_input", 2, "not a Boolean"), ("Binary_input", "xyz", "not hexadecimal")]:
        p = tmp_path / "s.toml"
        p.write_text(f'[experiment]\nstop_time = 0.2\nstep_size = 0.1\n[slaves.a]\nfmu = "{f3}"\n'
                     f'[slaves.a.parameters]\n{name} = {value!r}\n'.replace("'", '"'))
        with pytest.raises(ScenarioError, match=message) as e:
            cosim.simulate(p, progress=False)
        assert str(e.value).startswith(f"{p}:7:")
    big = scenario(f3, ["Int64"], {"Int64": 2**53 + 1})
    with pytest.raises(SlaveError, match="cannot record Int64_output = 9007199254740993 exactly"):
        cosim.simulate(big, progress=False)


def test_events_on_integer_and_enumeration_inputs(cfmus):
    sc = scenario(cfmus["Feedthrough3"], ["UInt8"], VALUES)
    sc["connections"] = []
    sc["outputs"] = {"variables": ["a.UInt8_output", "a.Enumeration_output"]}
    sc["events"] = [{"time": 0.1, "variable": "a.UInt8_input", "value": 7.0},
                    {"time": 0.2, "variable": "a.Enumeration_input", "value": "green"}]
    r = cosim.simulate(sc, progress=False)
    # an event acts from the step that starts at its time: the record at that time is still the old value
    np.testing.assert_array_equal(r["a.UInt8_output"], [200, 200, 7, 7])
    np.testing.assert_array_equal(r["a.Enumeration_output"], [1, 1, 1, 2])
    sc["events"] = [{"time": 0.1, "variable": "a.UInt8_input", "value": -1}]
    with pytest.raises(ScenarioError, match=r"-1 is outside the range of UInt8"):
        cosim.simulate(sc, progress=False)


@pytest.mark.parametrize("fmi", ["", "3"])
def test_string_and_binary_reach_the_results_files_through_set_and_connections(cfmus, tmp_path, fmi):
    types = ["String", "Binary"] if fmi else ["String"]
    toml = tmp_path / "s.toml"
    toml.write_text(f'[experiment]\nstop_time = 0.2\nstep_size = 0.1\n[slaves.a]\nfmu = "{cfmus["Feedthrough" + fmi]}"\n'
                    f'[slaves.b]\nfmu = "{cfmus["Feedthrough" + fmi]}"\n'
                    + "".join(f'[[connections]]\nfrom = "a.{t}_output"\nto = "b.{t}_input"\n' for t in types)
                    + f"[outputs]\nvariables = {[f'b.{t}_output' for t in types] + ['a.Float64_output']}\n".replace("'", '"'))
    text = 'say "héllo", twice'
    sets = ["--set", f"a.String_input={text}", "--set", "a.Float64_input=2.5"] + (["--set", "a.Binary_input=00ff22"] if fmi else [])
    for fmt in ("csv", "parquet"):
        out = tmp_path / fmt
        assert main(["run", str(toml), "--out", str(out), "--format", fmt, "--no-progress", *sets]) == 0
        r = cosim.load_result(out / f"s.{fmt}")
        assert list(r["b.String_output"]) == [text] * 3, fmt
        assert list(r["a.Float64_output"]) == [2.5] * 3
        if fmi:   # parquet keeps bytes; the CSV writes them as 0x-prefixed hexadecimal
            assert list(r["b.Binary_output"]) == [b"\x00\xff\x22" if fmt == "parquet" else "0x00ff22"] * 3, fmt
    assert '"say ""héllo"", twice"' in (tmp_path / "csv" / "s.csv").read_text(encoding="utf-8")


def test_mat_files_leave_strings_out_with_a_warning(cfmus, tmp_path, caplog):
    r = cosim.simulate(scenario(cfmus["Feedthrough"], ["Float64", "String"], VALUES), progress=False)
    with caplog.at_level("WARNING"):
        r.to_mat(tmp_path / "r.mat")
    assert "MAT v4 holds numbers only: b.String_output" in caplog.text
    assert cosim.load_result(tmp_path / "r.mat").names == ["b.Float64_output"]
