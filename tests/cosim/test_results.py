"""Results round-trip through CSV, Parquet and Dymola MAT v4; the CLI writes them and a plot."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.io

from cosim import Connection, Execution, System, load_result
from cosim.cli import main
from cosim.slaves import FunctionSlave

MS = 1_000_000


@pytest.fixture
def result():
    a = FunctionSlave("a", outputs={"y": lambda t, dt, v: np.sin(7 * (t + dt)) / 3}, direct_feedthrough=False)
    b = FunctionSlave("b", inputs={"u": 0.0}, parameters={"k": 2.5}, outputs={"der(z)": lambda t, dt, v: v["k"] * v["u"]})
    return Execution(System([a, b], [Connection("a.y", "b.u")], MS), 0, 100 * MS,
                     output_interval_ns=5 * MS).run()


@pytest.mark.parametrize("fmt", ["csv", "parquet", "mat"])
def test_round_trip(result, tmp_path, fmt):
    path = result.save(tmp_path / f"r.{fmt}")
    back = load_result(path)
    assert back.names == result.names
    np.testing.assert_array_equal(back.time_ns, result.time_ns)
    np.testing.assert_array_equal(back.data, result.data)  # lossless: 17 digits in CSV


def test_csv_is_fmi_cross_check_format(result, tmp_path):
    text = result.to_csv(tmp_path / "r.csv").read_text().splitlines()
    assert text[0] == '"time","a.y","b.u","b.der(z)"'
    assert text[1].split(",")[0] == "0.0" and len(text) == len(result) + 1


def test_mat_is_dymola_format_read_by_scipy(result, tmp_path):
    mat = scipy.io.loadmat(result.to_mat(tmp_path / "r.mat"), chars_as_strings=False)
    assert ["".join(row).strip() for row in mat["Aclass"]] == ["Atrajectory", "1.1", "", "binTrans"]
    names = ["".join(col).strip() for col in mat["name"].T]
    assert names[0] == "Time" and "b.k" in names and "b.der(z)" in names
    info = mat["dataInfo"]
    j = names.index("b.der(z)")
    assert info[0, j] == 2  # trajectory block
    np.testing.assert_array_equal(mat["data_2"][info[1, j] - 1], result["b.der(z)"])
    np.testing.assert_array_equal(mat["data_2"][0], result.time)
    k = names.index("b.k")
    assert info[0, k] == 1 and mat["data_1"][info[1, k] - 1, 0] == 2.5
    assert mat["data_1"][0].tolist() == [0.0, 0.1]


def test_pandas_and_plot(result, tmp_path):
    df = result.to_pandas()
    assert df.index.name == "time" and list(df.columns) == result.names
    np.testing.assert_array_equal(df["b.u"].to_numpy(), result["b.u"])
    result.plot(tmp_path / "r.png", ["a.y"])
    assert (tmp_path / "r.png").read_bytes()[:4] == b"\x89PNG"


def test_cli_run_writes_results_plot_and_reports_errors(tmp_path, capsys):
    sc = tmp_path / "s.toml"
    sc.write_text("""
[experiment]
stop_time = 0.05
step_size = 0.001
[slaves.n]
block = "cosim.blocks.noise.WhiteNoise"
[slaves.pid]
block = "cosim.blocks.pid.PID"
parameters = { kp = 3.0 }
[[connections]]
from = "n.y"
to = "pid.measurement"
[outputs]
plot = ["pid.u"]
""")
    assert main(["run", str(sc), "--out", str(tmp_path / "o"), "--format", "mat", "--set", "pid.kp=1.5", "--no-progress"]) == 0
    r = load_result(tmp_path / "o" / "s.mat")
    np.testing.assert_allclose(r["pid.u"][1:], -1.5 * r["n.y"][1:])
    assert (tmp_path / "o" / "s.png").is_file() and (tmp_path / "o" / "s.json").is_file()
    assert main(["run", str(sc), "--set", "pid.kq=1", "--no-progress"]) == 2
    assert "did you mean 'kp'" in capsys.readouterr().err
