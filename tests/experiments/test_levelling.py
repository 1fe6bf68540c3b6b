"""Smoke test of the levelling study on a very short configuration (about 40 s on 2 cores)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from experiments import levelling

FMUS = Path(__file__).resolve().parents[2] / "fmus" / "build"

#: 200 s static record averaged per 2 s (100 block means: enough for ARIMA(3,1,1), which needs 51),
#: 10 s levelling runs (the raw loop settles in about 3 s), 12 s steady runs.
SHORT = levelling.Config(static_duration=200.0, average=2.0, fit_samples=5000, burn_in=10.0,
                         levelling_duration=10.0, transient_window=10.0, steady_duration=12.0, steady_start=6.0)

#: Levelled means |theta| below 1° over the last 5 s: the steady frame error has σ ≈ 0.23° in the
#: quick study (raw feedback), so 1° is about 4σ, while a loop that fails stays near 5° or runs away.
LEVEL_TOLERANCE = 1.0


@pytest.fixture(scope="module")
def study(tmp_path_factory):
    if not (FMUS / "PitchAxis.fmu").exists():
        pytest.fail("fmus/build/PitchAxis.fmu missing: run `make fmus`")
    out = tmp_path_factory.mktemp("levelling")
    return out, levelling.run(out, seed=7, config=SHORT)


def test_writes_report_json_and_figures(study):
    out, results = study
    assert json.loads((out / "results.json").read_text())["seed"] == 7
    text = (out / "report.md").read_text()
    assert "| experiment | raw |" in text and "paper raw" in text
    for name in results["figures"]:
        assert (out / name).stat().st_size > 10_000


def test_raw_accelerometer_loop_levels_from_both_sides(study):
    _, results = study
    for key in ("level_from_-5", "level_from_+5"):
        assert results[key]["raw"]["final_max_abs"] < LEVEL_TOLERANCE
        assert not results[key]["raw"]["diverged"]


def test_our_filter_with_the_identified_model_keeps_the_loop_closed(study):
    # no Q inflation: the fading factor acts in the transient, R-hat stays bounded
    _, results = study
    for key in ("level_from_-5", "level_from_+5"):
        ours = results[key]["adaptive"]
        assert ours["final_max_abs"] < LEVEL_TOLERANCE and ours["levelled"] and not ours["diverged"]
        assert ours["faded_share"] > 0.0
    r_max = 100.0 * results["static"]["filter_r"]
    for key in ("level_from_-5", "level_from_+5", "steady"):
        assert results[key]["sage-husa"]["r_hat_max"] <= r_max * (1 + 1e-9)  # R_max bounds SH too


def test_same_seed_same_numbers(study):
    # one closed-loop case re-run from scratch gives bit-identical numbers
    _, results = study
    model = levelling.filter_model(results["static"])
    df = levelling.levelling_case(levelling.load_base_scenario(), model, "adaptive", -5.0,
                                  SHORT.levelling_duration, 7)
    assert "sensor.b_k" in df and "sensor.lambda" in df
    again = json.loads(json.dumps(levelling.transient_metrics(df, SHORT.transient_window)))
    assert again == results["level_from_-5"]["adaptive"]


def test_static_filters_reduce_sigma_and_model_is_the_papers_order(study):
    _, results = study
    static = results["static"]
    assert static["model"]["order"] == [3, 1, 1]
    assert static["model"]["rate"] == levelling.SAMPLE_RATE
    assert static["identification"]["order"][1] in (0, 1)
    for variant in ("sage-husa", "adaptive"):
        assert static["sigma"][variant] < static["sigma"]["raw"]
    # on the ground (no turbulence) the raw angle is quieter than in flight
    assert results["static_ground"]["sigma"]["raw"] < static["sigma"]["raw"]
