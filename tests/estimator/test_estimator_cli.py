import json

import numpy as np
import pandas as pd
import pytest

from estimator.cli import main


@pytest.fixture
def data(tmp_csv, arma_sample):
    y = np.cumsum(arma_sample(3000, 4, scale=0.01))
    z = y + np.random.default_rng(4).normal(scale=0.05, size=y.size)
    return tmp_csv({"acc": z, "truth": y, "flat": np.ones(y.size)})


def test_identify_json(data, capsys):
    assert main(["identify", str(data), "--column", "acc", "--rate", "50", "--order", "3,1,1", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["order"] == [3, 1, 1] and len(out["ar"]) == 3 and out["sigma2"] > 0
    assert out["runs_test_u"] < -1.96 and "kpss_pvalue" in out and "ljung_box" in out


def test_identify_report_with_averaging(data, capsys):
    assert main(["identify", str(data), "--column", "acc", "--rate", "50", "--average", "0.2",
                 "--max-p", "2", "--max-q", "1"]) == 0
    out = capsys.readouterr().out
    assert "300 samples at 5 Hz" in out and "runs test U" in out and "selected by BIC" in out and "+-" in out


@pytest.mark.parametrize("name", ["kf", "sage-husa", "adaptive"])
def test_filter_writes_output_and_mse(data, tmp_path, capsys, name):
    out_file = tmp_path / f"{name}.csv"
    model_file = tmp_path / "model.json"
    model_file.write_text(json.dumps({"order": [3, 1, 1], "ar": [0.6, -0.4, 0.3], "ma": [0.5],
                                      "sigma2": 1e-4, "r": 0.0025, "rate": 50.0}))
    assert main(["filter", str(data), "--column", "acc", "--rate", "50", "--filter", name, "--model",
                 str(model_file), "--truth", "truth", "--out", str(out_file)]) == 0
    text = capsys.readouterr().out
    line = next(s for s in text.splitlines() if s.startswith("MSE against truth"))
    filtered, raw = (float(v) for v in line.split("filtered ")[1].split(", raw "))
    assert filtered < 0.5 * raw  # raw MSE is 0.0025, the model's noise
    frame = pd.read_csv(out_file)
    assert list(frame.columns) == ["time", "z", "truth", "estimate", "variance", "innovation", "r_hat", "b_k", "lambda"]
    assert len(frame) == 3000 and frame["time"].iloc[1] == pytest.approx(0.02)


def test_filter_fits_a_model_when_none_is_given(data, capsys):
    assert main(["filter", str(data), "--column", "acc", "--rate", "50", "--filter", "adaptive",
                 "--order", "3,1,1", "--fit-samples", "2000", "--truth", "truth"]) == 0
    assert "ARIMA(3, 1, 1) fitted on 2000 samples" in capsys.readouterr().out


@pytest.mark.parametrize("args, message", [
    (["--column", "pitch"], "no column 'pitch'; columns present: acc, truth, flat"),
    (["--column", "flat"], "constant"),
    (["--column", "acc", "--order", "9,1,9", "--average", "1"], "needs at least"),
])
def test_bad_input_one_line_exit_2(data, capsys, args, message):
    argv = ["identify", str(data), "--rate", "50", *args]
    if "--column" not in args:
        argv += ["--column", "acc"]
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and message in err[0]


def test_nan_and_usage_errors(tmp_csv, capsys):
    path = tmp_csv({"acc": [0.1, 0.2, np.nan] * 50})
    assert main(["filter", str(path), "--column", "acc", "--rate", "50", "--filter", "kf"]) == 2
    assert "NaN" in capsys.readouterr().err
    with pytest.raises(SystemExit) as exc:
        main(["identify", str(path), "--column", "acc", "--rate", "50", "--order", "3,1"])
    assert exc.value.code == 2
    assert len(capsys.readouterr().err.strip().splitlines()) == 1
