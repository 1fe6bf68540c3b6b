import numpy as np
import pandas as pd
import pytest

from estimator.errors import DataError
from estimator.series import Series, block_average, check_values, difference, load_series


def test_load_csv_and_parquet_give_the_same_series(tmp_path, tmp_csv):
    values = np.random.default_rng(0).normal(size=100)
    csv = tmp_csv({"t": np.arange(100), "acc": values})
    pq = tmp_path / "data.parquet"
    pd.DataFrame({"acc": values}).to_parquet(pq)
    a, b = load_series(csv, "acc", 50.0), load_series(pq, "acc", 50.0)
    np.testing.assert_allclose(a.values, values, rtol=1e-15)
    np.testing.assert_array_equal(a.values, b.values)
    assert a.rate == 50.0 and a.dt == 0.02 and a.name == "acc"


def test_missing_column_names_it_and_lists_the_others(tmp_csv):
    path = tmp_csv({"t": [0, 1, 2], "acc": [1.0, 2.0, 3.0]})
    with pytest.raises(DataError, match=r"no column 'pitch'; columns present: t, acc"):
        load_series(path, "pitch", 50.0)


def test_nan_is_reported_with_count_and_position(tmp_csv):
    path = tmp_csv({"acc": [1.0, 2.0, np.nan, 4.0, np.nan]})
    with pytest.raises(DataError, match=r"acc: 2 NaN or infinite value\(s\), first at sample 2"):
        load_series(path, "acc", 50.0)


def test_constant_series_is_rejected():
    with pytest.raises(DataError, match="constant"):
        check_values(np.full(100, 0.3), name="acc")


def test_too_few_samples_and_bad_files(tmp_path):
    with pytest.raises(DataError, match="3 samples, at least 10 needed"):
        check_values([1.0, 2.0, 3.0], min_samples=10)
    with pytest.raises(DataError, match="no such file"):
        load_series(tmp_path / "nope.csv", "acc", 50.0)
    (tmp_path / "x.txt").write_text("a\n1\n")
    with pytest.raises(DataError, match="unknown file type"):
        load_series(tmp_path / "x.txt", "a", 50.0)
    with pytest.raises(DataError, match="sample rate must be positive"):
        load_series(tmp_path / "x.txt", "a", 0.0)


def test_block_average_matches_pandas_groupby():
    rng = np.random.default_rng(1)
    s = Series(rng.normal(size=50 * 35 + 7), 50.0, "acc")
    avg = block_average(s, 10.0)
    expected = pd.Series(s.values[: 500 * 3]).groupby(np.arange(1500) // 500).mean().to_numpy()
    np.testing.assert_allclose(avg.values, expected, rtol=1e-12)
    assert avg.rate == pytest.approx(0.1)
    with pytest.raises(DataError, match="not a whole number of samples"):
        block_average(s, 0.013)
    with pytest.raises(DataError, match="at least 2 needed"):
        block_average(s, 30.0)


def test_difference_is_numpy_diff():
    y = np.cumsum(np.arange(10.0) ** 2)
    np.testing.assert_array_equal(difference(y, 1), np.diff(y))
    np.testing.assert_array_equal(difference(y, 2), np.diff(y, n=2))
    np.testing.assert_array_equal(difference(y, 0), y)
