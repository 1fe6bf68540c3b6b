"""Integer and Boolean parameters are declared with their own types and set through their own setters;
those that fix the structure (sizes, ranges, branches) are constants."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from fmpy import extract, read_model_description, simulate_fmu
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Slave

from fmus import build

CASES = Path(__file__).parent / "language" / "ch04_declarations.mo"


@pytest.fixture(scope="module", params=[2, 3])
def fmu(request, tmp_path_factory):
    return build([CASES], "Ch04.IntegerBoolean", tmp_path_factory.mktemp(f"typed{request.param}"),
                 fmi_version=request.param)


def test_parameters_keep_their_modelica_types(fmu):
    types = {v.name: v.type for v in read_model_description(str(fmu)).modelVariables}
    assert (types["n"], types["fast"], types["x"]) in (("Integer", "Boolean", "Real"), ("Int32", "Boolean", "Float64"))


@pytest.mark.parametrize("start", [{}, {"n": 5}, {"fast": False}, {"n": 1, "fast": True}])
def test_set_through_their_setters_they_change_the_decay(fmu, start):
    # der(x) = if fast then -n * x else -x, x(0) = 1
    rate = start.get("n", 3) if start.get("fast", True) else 1
    result = simulate_fmu(str(fmu), fmi_type="CoSimulation", stop_time=1.0, output_interval=0.25,
                          start_values=start, output=["x"])
    np.testing.assert_allclose(result["x"], np.exp(-rate * result["time"]), rtol=1e-6)


def test_an_integer_parameter_cannot_be_set_once_initialized(tmp_path):
    path = build([CASES], "Ch04.IntegerBoolean", tmp_path)
    md = read_model_description(str(path))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    slave = FMU2Slave(guid=md.guid, unzipDirectory=extract(str(path)), modelIdentifier=md.coSimulation.modelIdentifier)
    slave.instantiate()
    slave.setInteger([vr["n"]], [4])  # before initialization: taken
    slave.setupExperiment(startTime=0.0)
    slave.enterInitializationMode()
    slave.exitInitializationMode()
    assert slave.getInteger([vr["n"]]) == [4]
    slave.doStep(0.0, 0.5)
    np.testing.assert_allclose(slave.getReal([vr["x"]])[0], np.exp(-4 * 0.5), rtol=1e-6)
    with pytest.raises(FMICallException):  # an error: the instance is unusable from here on (FMI 2.0.4, 4.2.4)
        slave.setInteger([vr["n"]], [2])
    slave.freeInstance()


def test_parameters_that_fix_the_structure_are_constants(tmp_path):
    """N sizes f.x (through f.n) and fast picks an if-equation's branch: setting them could not change that."""
    path = build([Path(__file__).parent / "models" / "Structure.mo"], "Structure.Sized", tmp_path)
    variables = {v.name: v for v in read_model_description(str(path)).modelVariables}
    for name in ("N", "f.n", "fast"):
        assert (variables[name].causality, variables[name].variability) == ("local", "constant"), name
    assert variables["k"].causality == "parameter"  # an ordinary one stays settable
    assert [n for n in variables if n.startswith("f.x[")] == ["f.x[1]", "f.x[2]", "f.x[3]"]
    result = simulate_fmu(str(path), fmi_type="CoSimulation", stop_time=1.0, output_interval=0.5,
                          start_values={"k": 3.0}, output=["y", "f.x[3]"])
    np.testing.assert_allclose(result["y"], 3.0 / 3 * result["time"], rtol=1e-9)
    np.testing.assert_allclose(result["f.x[3]"], np.exp(-3 * result["time"]), rtol=1e-6)
    with pytest.raises(Exception, match="N"):
        simulate_fmu(str(path), fmi_type="CoSimulation", stop_time=1.0, start_values={"N": 4})
