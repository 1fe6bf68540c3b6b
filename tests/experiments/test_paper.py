"""The paper study on the bench: calibration, designed settling, bumpless POS failure, reproducibility, smoke run."""

from __future__ import annotations

import json
import math
from pathlib import Path

import control
import numpy as np
import pytest

import cosim
from experiments import cases, configs, design, paper
from experiments.configs import Config
from experiments.montecarlo import interval
from experiments.runner import simulate

FMUS = Path(__file__).resolve().parents[2] / "fmus" / "build"
pytestmark = pytest.mark.skipif(not (FMUS / "PitchAxis.fmu").exists(), reason="run `make fmus`")

#: 200 s static records averaged per 2 s (100 block means), 10 s levelling runs, 12 s steady runs.
SHORT = Config(static_duration=200.0, average=2.0, fit_samples=5000, burn_in=10.0, levelling_duration=10.0,
               transient_window=10.0, steady_duration=12.0, steady_start=6.0)


def test_bench_raw_static_sigma_is_the_papers_within_its_interval():
    # six one-hour records of the bench (frame still, control off), 1σ of the 50 Hz angle each
    sigmas = []
    for seed in range(6):
        sc = configs.static_scenario("bench", duration=3600.0)
        df = simulate(sc, stop_time=3600.0, seed=seed, label="static")
        sigmas.append(float(np.std(df["adc.y"].to_numpy())))
    lo, hi = interval(sigmas)["ci95"]
    assert lo <= configs.BENCH_STATIC_SIGMA <= hi, sigmas
    assert hi - lo < 0.1 * configs.BENCH_STATIC_SIGMA  # an interval narrow enough to mean something


def _theta(config_kwargs, *, platform=None, stop=8.0, seed=3):
    sc = configs.scenario("bench", duration=stop, **config_kwargs)
    sc["slaves"]["platform"]["parameters"].update(platform or {})
    return simulate(sc, stop_time=stop, seed=seed, label="levelling")


def test_small_levelling_step_follows_the_linear_design_and_settles_in_time():
    # design model (no Coulomb friction), 2° below level: small enough for no limit to act
    d, systems = design.design()
    df = _theta({"phi0_deg": -2.0}, platform=design.DESIGN_PARAMETERS)
    t, theta = df.index.to_numpy(), df["platform.theta"].to_numpy()
    lin = control.step_response(systems["closed"], t)
    predicted = -2.0 + 2.0 * np.squeeze(lin.outputs)
    assert np.max(np.abs(theta - predicted)) < 0.1 * 2.0
    settled = t >= d.settling_time_s * 1.2
    assert np.max(np.abs(theta[settled])) < 0.02 * 2.0 + 0.02  # the 2 % band, plus the accelerometer noise


def test_levelling_from_5_deg_with_friction_levels_within_the_designed_time():
    d, _ = design.design()
    df = _theta({"phi0_deg": -5.0})
    t = cases.run_metrics.settling_time(df, cases.run_metrics.LEVELLED)
    assert t < d.settling_time_s


def test_pos_failure_switch_is_bumpless():
    # the accelerometer reads 0.5° off (a bias): without bumpless transfer the rate command would step
    bias = {"acc.b1": 9.80665 * math.radians(0.5)}
    jumps = {}
    for bumpless in (True, False):
        sc = configs.scenario("bench", duration=4.0, pos_failure_at=3.0, controller={"bumpless": bumpless})
        sc["slaves"]["platform"]["parameters"].update(bias)
        r = cosim.simulate(sc, stop_time=4.0, seed=5, output_interval=1e-3, progress=False).to_pandas()
        cmd = r["controller.rate_command"].to_numpy()
        k = int(np.searchsorted(r.index.to_numpy(), 3.0))
        before = np.max(np.abs(np.diff(cmd[k - 1000:k])))
        jumps[bumpless] = (float(np.max(np.abs(np.diff(cmd[k - 1:k + 2])))), float(before))
    (on, scale), (off, _) = jumps[True], jumps[False]
    assert on <= 1.5 * scale, jumps
    assert off > 5 * scale and off == pytest.approx(design.design()[0].kp_pos * math.radians(0.5), rel=0.2), jumps


def test_same_seed_same_numbers():
    params = {"config": "bench", "arm": "adaptive", "phi0": -5.0, "levelling_duration": 5.0, "transient_window": 5.0,
              "model": _MODEL}
    a, b = cases.levelling_case(params, 11), cases.levelling_case(params, 11)
    assert a == b
    assert cases.levelling_case(params, 12)["mse"] != a["mse"]


_MODEL = {"order": [3, 1, 1], "ar": [-0.43, -0.34, -0.18], "ma": [-0.58], "sigma2": 1.9e-8, "r": 3.3e-4,
          "mean": 0.0, "rate": 50.0, "bse": {"r": 1e-5}}


def test_paper_study_smoke(tmp_path, monkeypatch):
    # one value of each sensitivity (the report reads b = 0.97 and R_max = 2 R) keeps the smoke run short
    monkeypatch.setattr(paper, "SENSITIVITY_B", (0.97,))
    monkeypatch.setattr(paper, "SENSITIVITY_R_MAX", (2.0,))
    summary = paper.run(tmp_path, seeds=2, durations=SHORT, workers=2, progress=False)
    on_disk = json.loads((tmp_path / "summary.json").read_text())
    assert on_disk["config"] == "bench" and on_disk["seeds"] == 2
    for key in ("static", "dynamic_minus5", "dynamic_plus5", "steady"):
        for arm in configs.ARMS:
            s = on_disk[key][arm]
            assert s["n"] == 2 and s["ci95"][0] <= s["mean"] <= s["ci95"][1]
        assert set(on_disk[key]["paired"]) == {"adaptive-sage_husa", "adaptive-raw"}
    assert on_disk["design"]["phase_margin_deg"] == pytest.approx(60.0, abs=0.1)
    assert on_disk["design"]["with_filter_lag"]["phase_margin_deg"] < on_disk["design"]["phase_margin_deg"]
    arms = on_disk["design"]["arms"]
    assert set(arms) == set(configs.ARMS) and arms["raw"]["gains"] == on_disk["design"]["gains"]
    for arm in ("sage_husa", "adaptive"):
        assert arms[arm]["filter_lag"] and arms[arm]["phase_margin_deg"] == pytest.approx(60.0, abs=0.1)
        assert arms[arm]["crossover_hz"] < arms["raw"]["crossover_hz"]
    assert arms["sage_husa"]["shared_with"] == ["adaptive"]
    text = (tmp_path / "report.md").read_text()
    assert "| experiment | raw |" in text and "paper raw" in text and "Paired differences" in text
    assert "Each arm's own position loop" in text and "in the loop.**" in text
    for name in summary["figures"]:
        assert (tmp_path / name).stat().st_size > 10_000
    assert {"fig4_static_record.png", "fig7_levelling.png", "fig8_steady.png"} <= set(summary["figures"])
    assert on_disk["pos_failure"]["raw"]["error_after"]["n"] == 2
    for key in ("dynamic_minus5", "dynamic_plus5"):
        assert all(0 <= on_disk[key][arm]["levelled"] <= 2 for arm in configs.ARMS)
    # the docs' generated section comes from this summary.json
    from experiments import paper_docs

    doc = tmp_path / "doc.md"
    doc.write_text("text\n<!-- paper:bench -->\n<!-- /paper:bench -->\nmore\n")
    assert paper_docs.update(tmp_path, doc) == "bench"
    written = doc.read_text()
    assert written.startswith("text\n<!-- paper:bench -->\nGenerated by") and written.endswith("<!-- /paper:bench -->\nmore\n")
    assert "| experiment | raw |" in written and "Each arm's own position loop" in written and "2 seeds" in written
    assert "Where and why" in written and on_disk["why"] in written and on_disk["why"] in text


def test_sage_husa_levelling_with_its_own_design_stays_bounded_and_is_slow():
    # the filtered arms' position loop is designed with the filter's steady lag: a loop some 100 times slower
    params = {"config": "bench", "arm": "sage_husa", "model": _MODEL}
    own = design.arm_designs(_MODEL)["sage_husa"]
    df = cases.levelling_record(params, 3, phi0_deg=-5.0, duration=10.0)
    theta = df["platform.theta"].to_numpy()
    assert np.max(np.abs(theta)) <= 5.0 + 1e-6  # bounded: never beyond where it started
    assert 1.0 < abs(theta[-1]) < 5.0  # moving towards level, far from levelled after 10 s ...
    assert own.settling_time_s > 10.0  # ... as its designed settling time says
    # with the raw converter's gains (PM -57° with the filter's lag) the same run is lost
    raw = cases.levelling_record({**params, "controller": design.controller_gains()}, 3, phi0_deg=-5.0, duration=10.0)
    assert np.max(np.abs(raw["platform.theta"].to_numpy())) > cases.run_metrics.DIVERGED


def test_paper_docs_rewrites_only_the_marked_section(tmp_path):
    from experiments import paper_docs
    from experiments.errors import StudyError

    doc = tmp_path / "doc.md"
    doc.write_text("before\n<!-- paper:bench -->\nold numbers\n<!-- /paper:bench -->\nafter\n")
    assert paper_docs.rewrite(doc.read_text(), "bench", "new") == "before\n<!-- paper:bench -->\nnew\n<!-- /paper:bench -->\nafter\n"
    with pytest.raises(StudyError):
        paper_docs.rewrite("no markers", "bench", "new")
    with pytest.raises(StudyError):
        paper_docs.rewrite("<!-- /paper:bench --> <!-- paper:bench -->", "bench", "new")
