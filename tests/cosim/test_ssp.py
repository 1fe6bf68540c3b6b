"""SSP import and export: a scenario written as a .ssp (valid against the SSP 1.0 schemas fmpy
ships) runs to the same results bit for bit, from Python and from the command line."""

from __future__ import annotations

import zipfile

import pytest

import cosim
from cosim import ScenarioError
from cosim.cli import main
from cosim.ssp import load_ssp, save_ssp


def loop_scenario(cfmus) -> cosim.Scenario:
    f = str(cfmus["Gain"])
    return cosim.Scenario.from_dict({
        "title": "loop", "seed": 5, "experiment": {"stop_time": 1.0, "step_size": 0.1},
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
    r1, r2 = cosim.simulate(sc, progress=False), cosim.simulate(again, progress=False)
    assert r1.names == r2.names and r1.data.tobytes() == r2.data.tobytes()
    assert r2.info["events_applied"] == [(0.5, "a.c", 2.0)]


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
    with pytest.raises(ScenarioError, match=r"bad.ssp: invalid SystemStructure.ssd"):
        load_ssp(bad)
    (tmp_path / "plain.ssp").write_text("not a zip")
    with pytest.raises(ScenarioError, match="not a System Structure Package"):
        cosim.prepare(tmp_path / "plain.ssp")
