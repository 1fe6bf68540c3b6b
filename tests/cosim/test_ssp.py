"""SSP import and export: a scenario written as a .ssp (valid against the SSP 1.0 schemas fmpy
ships) runs to the same results bit for bit, from Python and from the command line; a package
written here per SSP 1.0 with a nested system, a signal dictionary, parameter sets and mappings
and a unit conversion runs to the analytic result; malformed packages are errors with file:line."""

from __future__ import annotations

import zipfile

import numpy as np
from lxml import etree

import pytest

import cosim
from cosim import ScenarioError
from cosim.cli import main
from cosim.ssp import load_ssp, save_ssp


def loop_scenario(cfmus) -> cosim.Scenario:
    f = str(cfmus["Gain"])
    return cosim.Scenario.from_dict({
        "title": "loop", "seed": 5,
        "experiment": {"stop_time": 1.0, "step_size": 0.1, "algebraic_loops": {"method": "fixed-point", "relaxation": 0.9}},
        "slaves": {"a": {"fmu": f, "parameters": {"k": 0.8, "c": 1.0, "s": 2.0}},
                   "b": {"fmu": f, "interface": "me", "parameters": {"k": -0.6, "c": -0.5}},
                   "ball": {"fmu": str(cfmus["BouncingBall3"]), "parameters": {"e": 0.5}}},
        "connections": [{"from": "a.y", "to": "b.u", "gain": 1.2, "offset": 0.25}, {"from": "b.y", "to": "a.u"}],
        "events": [{"time": 0.5, "variable": "a.c", "value": 2.0}],
        "outputs": {"variables": ["a.y", "b.y", "ball.h"]}})


def test_round_trip_gives_the_same_scenario_and_results(cfmus, tmp_path):
    sc = loop_scenario(cfmus)
    again = load_ssp(save_ssp(sc, tmp_path / "loop.ssp"))   # read_ssd validates against the schemas
    assert [(c.source, c.target, c.gain, c.offset) for c in again.connections] == \
        [(c.source, c.target, c.gain, c.offset) for c in sc.connections]
    assert again.slaves["b"].interface == "me" and again.slaves["ball"].parameters == {"e": 0.5}
    assert (again.step_size, again.stop_time, again.seed) == (0.1, 1.0, 5)
    assert again.loops == {"method": "fixed-point", "relaxation": 0.9}
    r1, r2 = cosim.simulate(sc, progress=False), cosim.simulate(again, progress=False)
    assert r1.names == r2.names and r1.data.tobytes() == r2.data.tobytes()
    assert r2.info["events_applied"] == [(0.5, "a.c", 2.0)]


def test_round_trip_keeps_derivative_connections_and_interpolation(fmu_dir, tmp_path):
    """An SSD connection carries a value: a derivative connection and an input's interpolation travel
    in the scenario annotation, and the package gives the scenario's results bit for bit."""
    f = str(fmu_dir["Mass1"])
    sc = cosim.Scenario.from_dict({
        "experiment": {"stop_time": 0.2, "step_size": 0.01},
        "slaves": {"a": {"fmu": f}, "b": {"fmu": f}, "c": {"fmu": f, "interface": "me"}},
        "connections": [{"from": "a.x1", "to": "b.F", "gain": 3.0}, {"from": "a.v1", "to": "b.F", "derivative": 1, "gain": 3.0},
                        {"from": "a.x1", "to": "c.F", "interpolation": "hold"}]})
    again = load_ssp(save_ssp(sc, tmp_path / "d.ssp"))
    key = lambda c: (c.source, c.target, c.gain, c.derivative, c.interpolation)  # noqa: E731
    assert sorted(map(key, again.connections)) == sorted(map(key, sc.connections))
    r1, r2 = cosim.simulate(sc, progress=False), cosim.simulate(again, progress=False)
    assert r1.names == r2.names and r1.data.tobytes() == r2.data.tobytes()


def test_cli_runs_and_exports_ssp(cfmus, tmp_path, capsys):
    toml = tmp_path / "gain.toml"
    toml.write_text(f'[experiment]\nstop_time = 0.5\nstep_size = 0.1\n[slaves.g]\nfmu = "{cfmus["Gain"]}"\n'
                    '[slaves.g.parameters]\nc = 3.0\n')
    assert main(["export", str(toml), "--out", str(tmp_path / "gain.ssp")]) == 0
    assert main(["run", str(tmp_path / "gain.ssp"), "--out", str(tmp_path / "out"), "--no-progress"]) == 0
    assert cosim.load_result(tmp_path / "out" / "gain.csv")["g.y"][-1] == 3.0


def test_what_ssp_cannot_hold_is_a_clear_error(cfmus, tmp_path):
    sc = cosim.Scenario.from_dict({"slaves": {"pid": {"block": "cosim.blocks.pid.PID"}}})
    with pytest.raises(ScenarioError, match="slave 'pid' is a Python block or instance; an SSP holds FMUs only"):
        save_ssp(sc, tmp_path / "x.ssp")
    bad = tmp_path / "bad.ssp"
    with zipfile.ZipFile(bad, "w") as z:
        z.writestr("SystemStructure.ssd", "<ssd:SystemStructureDescription xmlns:ssd="
                   "'http://ssp-standard.org/SSP1/SystemStructureDescription' version='1.0'/>")
    with pytest.raises(ScenarioError, match=r"bad.ssp:SystemStructure.ssd:1: not valid SSP 1.0: .*Expected is \( ssd:System \)"):
        load_ssp(bad)
    (tmp_path / "plain.ssp").write_text("not a zip")
    with pytest.raises(ScenarioError, match="not a System Structure Package"):
        cosim.prepare(tmp_path / "plain.ssp")


# --- a package written per SSP 1.0 ---------------------------------------------------------------
SSC, SSD_NS = "http://ssp-standard.org/SSP1/SystemStructureCommon", "http://ssp-standard.org/SSP1/SystemStructureDescription"
SSV, SSM = "http://ssp-standard.org/SSP1/SystemStructureParameterValues", "http://ssp-standard.org/SSP1/SystemStructureParameterMapping"
SSB = "http://ssp-standard.org/SSP1/SystemStructureSignalDictionary"


def _real(name, kind, unit=None):
    u = f' unit="{unit}"' if unit else ""
    return f'<ssd:Connector name="{name}" kind="{kind}"><ssc:Real{u}/></ssd:Connector>'


def _inline(**values):
    ps = "".join(f'<ssv:Parameter name="{k}"><ssv:Real value="{v!r}"/></ssv:Parameter>' for k, v in values.items())
    return (f'<ssd:ParameterValues><ssv:ParameterSet version="1.0" name="p"><ssv:Parameters>{ps}'
            "</ssv:Parameters></ssv:ParameterSet></ssd:ParameterValues>")


def nested_ssd() -> str:
    """src.y [m] -> signal dictionary bus.cmd -> system plant's input -> plant/g.u [mm] (a unit
    conversion), plant/g.y -> (factor 0.5) plant's output -> (offset 0.25) sink.u.

    src: c, s from resources/src.ssv (offset = 1, slope = 3) through resources/src.ssm
    (offset -> c with factor 2 and offset 0.5; slope -> s): src.y = 2.5 + 3 t.
    plant/g: its own binding says k = 5, plant's binding (prefix "g.") k = 0.002 and c = 0.1,
    which win: g.y = 0.002 * 1000 (2.5 + 3 t) + 0.1 = 5.1 + 6 t; sink.y = sink.u = 2.8 + 3 t.
    """
    lines = [
        '<?xml version="1.0" encoding="UTF-8"?>',
        f'<ssd:SystemStructureDescription xmlns:ssd="{SSD_NS}" xmlns:ssc="{SSC}" xmlns:ssv="{SSV}" xmlns:ssm="{SSM}" '
        f'xmlns:ssb="{SSB}" version="1.0" name="nested">',
        '<ssd:System name="root">',
        "<ssd:Elements>",
        '<ssd:Component name="src" type="application/x-fmu-sharedlibrary" source="resources/gain.fmu">',
        f'<ssd:Connectors>{_real("y", "output", "m")}</ssd:Connectors>',
        '<ssd:ParameterBindings><ssd:ParameterBinding source="resources/src.ssv">',
        '<ssd:ParameterMapping source="resources/src.ssm"/>',
        "</ssd:ParameterBinding></ssd:ParameterBindings>",
        "</ssd:Component>",
        '<ssd:SignalDictionaryReference name="busref" dictionary="bus">',
        '<ssd:Connectors><ssd:Connector name="cmd" kind="inout"><ssc:Real/></ssd:Connector></ssd:Connectors>',
        "</ssd:SignalDictionaryReference>",
        '<ssd:System name="plant">',
        f'<ssd:Connectors>{_real("in", "input")}{_real("out", "output")}</ssd:Connectors>',
        f'<ssd:ParameterBindings><ssd:ParameterBinding prefix="g.">{_inline(k=0.002, c=0.1)}</ssd:ParameterBinding>'
        "</ssd:ParameterBindings>",
        "<ssd:Elements>",
        '<ssd:Component name="g" type="application/x-fmu-sharedlibrary" source="resources/gain.fmu">',
        f'<ssd:Connectors>{_real("u", "input", "mm")}{_real("y", "output")}</ssd:Connectors>',
        f"<ssd:ParameterBindings><ssd:ParameterBinding>{_inline(k=5.0)}</ssd:ParameterBinding></ssd:ParameterBindings>",
        "</ssd:Component>",
        "</ssd:Elements>",
        "<ssd:Connections>",
        '<ssd:Connection startConnector="in" endElement="g" endConnector="u"/>',
        '<ssd:Connection startElement="g" startConnector="y" endConnector="out">'
        '<ssc:LinearTransformation factor="0.5"/></ssd:Connection>',
        "</ssd:Connections>",
        "</ssd:System>",
        '<ssd:Component name="sink" type="application/x-fmu-sharedlibrary" source="resources/gain.fmu">',
        f'<ssd:Connectors>{_real("u", "input")}{_real("y", "output")}</ssd:Connectors>',
        f"<ssd:ParameterBindings><ssd:ParameterBinding>{_inline(k=1.0, c=0.0)}</ssd:ParameterBinding></ssd:ParameterBindings>",
        "</ssd:Component>",
        "</ssd:Elements>",
        "<ssd:Connections>",
        '<ssd:Connection startElement="src" startConnector="y" endElement="busref" endConnector="cmd"/>',
        '<ssd:Connection startElement="busref" startConnector="cmd" endElement="plant" endConnector="in"/>',
        '<ssd:Connection startElement="plant" startConnector="out" endElement="sink" endConnector="u">'
        '<ssc:LinearTransformation offset="0.25"/></ssd:Connection>',
        "</ssd:Connections>",
        '<ssd:SignalDictionaries><ssd:SignalDictionary name="bus">',
        '<ssb:SignalDictionary version="1.0"><ssb:DictionaryEntry name="cmd"><ssc:Real unit="m"/></ssb:DictionaryEntry>'
        "</ssb:SignalDictionary>",
        "</ssd:SignalDictionary></ssd:SignalDictionaries>",
        "</ssd:System>",
        '<ssd:Units><ssc:Unit name="m"><ssc:BaseUnit m="1"/></ssc:Unit>',
        '<ssc:Unit name="mm"><ssc:BaseUnit m="1" factor="0.001"/></ssc:Unit></ssd:Units>',
        '<ssd:DefaultExperiment startTime="0" stopTime="1"/>',
        "</ssd:SystemStructureDescription>",
    ]
    return "\n".join(lines) + "\n"


SSV_FILE = (f'<?xml version="1.0" encoding="UTF-8"?>\n<ssv:ParameterSet xmlns:ssv="{SSV}" version="1.0" name="src">'
            '<ssv:Parameters><ssv:Parameter name="offset"><ssv:Real value="1.0"/></ssv:Parameter>'
            '<ssv:Parameter name="slope"><ssv:Real value="3.0"/></ssv:Parameter>'
            '<ssv:Parameter name="k"><ssv:Real value="0.0"/></ssv:Parameter></ssv:Parameters></ssv:ParameterSet>\n')
SSM_FILE = (f'<?xml version="1.0" encoding="UTF-8"?>\n<ssm:ParameterMapping xmlns:ssm="{SSM}" xmlns:ssc="{SSC}" version="1.0">'
            '<ssm:MappingEntry source="offset" target="c"><ssc:LinearTransformation factor="2" offset="0.5"/>'
            '</ssm:MappingEntry><ssm:MappingEntry source="slope" target="s"/></ssm:ParameterMapping>\n')


def write_package(path, cfmus, ssd, ssv=SSV_FILE, ssm=SSM_FILE):
    with zipfile.ZipFile(path, "w") as z:
        z.writestr("SystemStructure.ssd", ssd)
        z.write(cfmus["Gain"], "resources/gain.fmu")
        for name, text in (("resources/src.ssv", ssv), ("resources/src.ssm", ssm)):
            if text is not None:
                z.writestr(name, text)
    return path


def line_of(text, needle):
    return next(i for i, line in enumerate(text.splitlines(), 1) if needle in line)


def test_nested_system_dictionary_parameter_sets_mappings_and_units(cfmus, tmp_path):
    sc = load_ssp(write_package(tmp_path / "nested.ssp", cfmus, nested_ssd()))
    assert sorted(sc.slaves) == ["plant/g", "sink", "src"]
    assert sc.slaves["src"].parameters == {"c": 2.5, "s": 3.0, "k": 0.0}
    assert sc.slaves["plant/g"].parameters == {"k": 0.002, "c": 0.1}
    conns = {(c.source, c.target): (c.gain, c.offset) for c in sc.connections}
    assert conns == {("src.y", "plant/g.u"): (pytest.approx(1000.0), 0.0), ("plant/g.y", "sink.u"): (0.5, 0.25)}
    r = cosim.simulate(sc, step_size=0.1, progress=False)
    t = r.time
    assert t[-1] == pytest.approx(1.0)
    np.testing.assert_allclose(r["src.y"], 2.5 + 3 * t, rtol=1e-12)
    np.testing.assert_allclose(r["plant/g.y"], 5.1 + 6 * t, rtol=1e-12)
    np.testing.assert_allclose(r["sink.y"], 2.8 + 3 * t, rtol=1e-12)


def test_nested_round_trip_keeps_the_systems_and_the_results(cfmus, tmp_path):
    sc = load_ssp(write_package(tmp_path / "nested.ssp", cfmus, nested_ssd()))
    sc.step_size = 0.1
    out = save_ssp(sc, tmp_path / "again.ssp")
    with zipfile.ZipFile(out) as z:
        root = etree.fromstring(z.read("SystemStructure.ssd"))
        assert {"resources/src.ssv", "resources/plant/g.ssv", "resources/sink.ssv"} <= set(z.namelist())
    ns = {"ssd": SSD_NS}
    assert root.find("ssd:System/ssd:Elements/ssd:System[@name='plant']/ssd:Elements/ssd:Component[@name='g']", ns) is not None
    again = load_ssp(out)
    assert [(c.source, c.target, c.gain, c.offset) for c in again.connections] == \
        [(c.source, c.target, c.gain, c.offset) for c in sc.connections]
    assert {n: s.parameters for n, s in again.slaves.items()} == {n: s.parameters for n, s in sc.slaves.items()}
    r1, r2 = cosim.simulate(sc, progress=False), cosim.simulate(again, progress=False)
    assert r1.names == r2.names and r1.data.tobytes() == r2.data.tobytes()


_GOOD = nested_ssd()


@pytest.mark.parametrize("old, new, needle, message", [
    ('kind="inout"', 'kind="sideways"', 'kind="sideways"', "not valid SSP 1.0: .*kind.*sideways"),
    ('endElement="sink" endConnector="u"', 'endElement="sunk" endConnector="u"', 'endElement="sunk"',
     "connection names element 'sunk', which is not in system the root"),
    ('dictionary="bus"', 'dictionary="bux"', 'dictionary="bux"', "signal dictionary 'bux' of 'busref' is not defined"),
    ('<ssd:Connectors><ssd:Connector name="y" kind="output"><ssc:Real unit="m"/>',
     '<ssd:Connectors><ssd:Connector name="y" kind="output"><ssc:Integer/>', "<ssc:Integer/>",
     "connector 'y' is declared Integer but the variable is Real"),
    ('<ssc:Real unit="mm"/>', '<ssc:Real unit="s"/>', 'startConnector="in" endElement="g"',   # no m -> s conversion
     "unit mismatch on src.y -> plant/g.u: the source is in 'm', the target in 's'"),
    ('<ssd:Connection startConnector="in" endElement="g" endConnector="u"/>',
     '<ssd:Connection startConnector="in" endElement="g" endConnector="u"/>'
     '<ssd:Connection startConnector="in" endElement="g" endConnector="u"/>', 'startConnector="in" endElement="g"',
     "connector plant/g.u is driven twice"),
    ("</ssd:Component>", "</ssd:Componen>", "</ssd:Componen>", "malformed XML: Opening and ending tag mismatch"),
])
def test_malformed_packages_are_errors_with_file_and_line(cfmus, tmp_path, old, new, needle, message):
    assert old in _GOOD
    ssd = _GOOD.replace(old, new, 1)
    with pytest.raises(ScenarioError, match=message) as e:
        load_ssp(write_package(tmp_path / "bad.ssp", cfmus, ssd))
    assert f"bad.ssp:SystemStructure.ssd:{line_of(ssd, needle)}:" in str(e.value)


def test_missing_or_invalid_parameter_files_name_their_place(cfmus, tmp_path):
    with pytest.raises(ScenarioError, match="resources/src.ssv is referenced but not in the package") as e:
        load_ssp(write_package(tmp_path / "a.ssp", cfmus, _GOOD, ssv=None))
    assert f"SystemStructure.ssd:{line_of(_GOOD, 'source=\"resources/src.ssv\"')}" in str(e.value)
    with pytest.raises(ScenarioError, match=r"resources/src.ssm:2: not valid SSP 1.0"):
        load_ssp(write_package(tmp_path / "b.ssp", cfmus, _GOOD, ssm=SSM_FILE.replace('source="slope" ', "")))
