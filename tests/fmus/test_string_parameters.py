"""String parameters are FMI String parameters: declared with their start, read and set before initialization."""

from __future__ import annotations

import shutil

import pytest
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave
from fmpy.fmi3 import FMU3Slave
from fmpy.validation import validate_fmu

from fmus import build
from tests.fmus.language.cases import HERE


@pytest.mark.parametrize("fmi", [2, 3])
def test_string_parameter_start_get_and_set(fmi, tmp_path):
    path = build([HERE / "ch04_declarations.mo"], "Ch04.StringParameter", tmp_path, fmi_version=fmi)
    assert validate_fmu(str(path)) == []
    md = read_model_description(str(path))
    strings = {v.name: v for v in md.modelVariables if v.type == "String"}
    assert {n: (v.start, v.causality, v.variability) for n, v in strings.items()} == {
        "name": ("pitch", "parameter", "fixed"), "unused": ("", "parameter", "fixed")}
    vrs = [strings["name"].valueReference, strings["unused"].valueReference]
    folder = extract(str(path), unzipdir=tmp_path / "fmu")
    fmu = (FMU2Slave if fmi == 2 else FMU3Slave)(guid=md.guid, unzipDirectory=folder, instanceName="s",
                                                 modelIdentifier=md.coSimulation.modelIdentifier)
    fmu.instantiate()
    text = (lambda values: [v.decode() for v in values]) if fmi == 2 else list
    assert text(fmu.getString(vrs)) == ["pitch", ""]
    fmu.setString(vrs[:1], ["roll"])
    if fmi == 2:
        fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    fmu.doStep(0.0, 0.5)
    assert text(fmu.getString(vrs)) == ["roll", ""]
    with pytest.raises(Exception, match="SetString"):  # a fixed parameter: not after initialization
        fmu.setString(vrs[:1], ["yaw"])
    fmu.freeInstance()
    shutil.rmtree(folder)


@pytest.mark.parametrize("fmi", [2, 3])
def test_a_compared_string_parameter_is_a_constant(fmi, tmp_path):
    """mode == "fast" was decided at translation: mode is declared a constant, and setting it is an error."""
    path = build([HERE / "ch04_declarations.mo"], "Ch04.StringInEquation", tmp_path, fmi_version=fmi)
    assert validate_fmu(str(path)) == []
    md = read_model_description(str(path))
    strings = {v.name: (v.start, v.causality, v.variability) for v in md.modelVariables if v.type == "String"}
    assert strings == {"mode": ("fast", "local", "constant"), "axis": ("pitch", "local", "constant")}
    mode = next(v.valueReference for v in md.modelVariables if v.name == "mode")
    folder = extract(str(path), unzipdir=tmp_path / "fmu")
    fmu = (FMU2Slave if fmi == 2 else FMU3Slave)(guid=md.guid, unzipDirectory=folder, instanceName="s",
                                                 modelIdentifier=md.coSimulation.modelIdentifier)
    fmu.instantiate()
    with pytest.raises(Exception, match="SetString"):
        fmu.setString([mode], ["slow"])
    fmu.freeInstance()
    shutil.rmtree(folder)
