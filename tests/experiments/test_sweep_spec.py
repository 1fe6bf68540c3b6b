"""Sweep files: bad ones refused with file:line and the nearest valid name; designs."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from experiments.sweep import SweepError, load_sweep

ROOT = Path(__file__).resolve().parents[2]
SCENARIO = (ROOT / "experiments" / "scenarios" / "pitch_levelling.toml").as_posix()

GOOD = f'''scenario = "{SCENARIO}"
stop_time = 2.0
seeds = 3

[parameters]
"controller.kp" = [120.0, 240.0]
"platform.frame.J" = {{ low = 1.5, high = 2.5, num = 5 }}

[metrics]
rms_theta = {{ function = "rms", variable = "platform.theta", after = 1.0 }}
settle = {{ function = "experiments.metrics:settling_time", variable = "platform.theta", band = 0.0175 }}
'''


def _write(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "bad.toml"
    path.write_text(text)
    return path


def _refused(tmp_path: Path, old: str, new: str) -> SweepError:
    assert old in GOOD
    with pytest.raises(SweepError) as info:
        load_sweep(_write(tmp_path, GOOD.replace(old, new)))
    return info.value


def _line(text: str, needle: str) -> int:
    return next(i + 1 for i, line in enumerate(text.splitlines()) if needle in line)


def test_good_sweep_lists_grid_times_seeds(tmp_path):
    sw = load_sweep(_write(tmp_path, GOOD))
    runs = sw.runs()
    assert len(runs) == 2 * 5 * 3
    assert sorted({p["platform.frame.J"] for p, _ in runs}) == pytest.approx([1.5, 1.75, 2.0, 2.25, 2.5])
    assert sorted({s for _, s in runs}) == [1, 2, 3]


@pytest.mark.parametrize("old, new, needle, message", [
    ('"platform.frame.J"', '"platform.J"', "platform.J", "did you mean 'frame.J'"),
    ('"controller.kp"', '"controler.kp"', "controler.kp", "did you mean 'controller'"),
    ('function = "rms"', 'function = "rmss"', "rmss", "did you mean 'rms'"),
    ('variable = "platform.theta", after', 'variable = "platform.thetta", after', "thetta", "did you mean 'theta'"),
    ("band = 0.0175", "bandd = 0.0175", "bandd", "did you mean 'band'"),
    ("num = 5", "num = 0", "num = 0", "num"),
    ("low = 1.5, high = 2.5", "low = 2.5, high = 1.5", "low = 2.5", "empty"),
    ('"controller.kp" = [120.0, 240.0]', '"controller.kp" = []', '"controller.kp"', "empty list"),
    ("seeds = 3", "sedes = 3", "sedes", "did you mean 'seeds'"),
    ("after = 1.0", "after = 5.0", "rms_theta", "outside the run"),
    ("{ low = 1.5, high = 2.5, num = 5 }", '["heavy"]', "heavy", "Real"),
    ("seeds = 3", "seeds = 3\nseeds = 4", "seeds = 4", "invalid TOML"),
    ("experiments.metrics:settling_time", "experiments.metrics:setling_time", "setling", "did you mean 'settling_time'"),
])
def test_bad_sweep_names_line_and_nearest_name(tmp_path, old, new, needle, message):
    err = _refused(tmp_path, old, new)
    text = GOOD.replace(old, new)
    assert err.where == f"{tmp_path / 'bad.toml'}:{_line(text, needle)}", str(err)
    assert message in str(err)


def test_study_function_errors(tmp_path):
    with pytest.raises(SweepError, match="did you mean 'quadratic'"):
        load_sweep({"run": "tests.experiments.sweep_studies:quadratc", "parameters": {"x": [1]}})
    with pytest.raises(SweepError, match="cannot import module 'tests.experiments.nope'"):
        load_sweep({"run": "tests.experiments.nope:f"})
    with pytest.raises(SweepError, match="both swept and a constant"):
        load_sweep({"run": "tests.experiments.sweep_studies:quadratic", "parameters": {"c": [1]}, "constants": {"c": 2}})


def test_random_and_latin_hypercube_designs():
    base = {"run": "tests.experiments.sweep_studies:quadratic", "samples": 40, "sample_seed": 3,
            "parameters": {"x": {"low": -1.0, "high": 3.0}, "arm": ["raw", "sage_husa", "adaptive", "x4"]}}
    lhs = load_sweep({**base, "method": "lhs"}).points()
    x = np.array([p["x"] for p in lhs])
    assert len(lhs) == 40 and x.min() >= -1.0 and x.max() <= 3.0
    # Latin hypercube: exactly one sample in each of the 40 equal strata of the range
    assert sorted(np.floor((x + 1.0) / 4.0 * 40).astype(int)) == list(range(40))
    arms = [p["arm"] for p in lhs]
    assert all(arms.count(a) == 10 for a in base["parameters"]["arm"])
    rnd = load_sweep({**base, "method": "random"}).points()
    assert rnd == load_sweep({**base, "method": "random"}).points()  # sample_seed fixes the draw
    with pytest.raises(SweepError, match="needs 'samples"):
        load_sweep({**base, "method": "lhs", "samples": 0})
    with pytest.raises(SweepError, match="applies to method"):
        load_sweep({**base, "method": "grid"})


def test_run_keys_follow_the_content_of_scenario_and_fmus(tmp_path):
    import shutil
    import zipfile

    from experiments.sweep.plan import plan_sweep

    build = ROOT / "fmus" / "build"
    for name in ("PitchAxis", "AircraftDisturbance"):
        shutil.copy(build / f"{name}.fmu", tmp_path / f"{name}.fmu")
    scenario = tmp_path / "scenario.toml"
    scenario.write_text(Path(SCENARIO).read_text().replace("../../fmus/build/", ""))
    sweep = {"scenario": str(scenario), "stop_time": 1.0, "seeds": 2, "parameters": {"controller.kp": [1.0, 2.0]},
             "metrics": {"m": {"function": "rms", "variable": "platform.theta"}}}

    def keys():
        return [j["key"] for j in plan_sweep(load_sweep(sweep)).jobs]

    first = keys()
    assert len(set(first)) == 4 and keys() == first  # distinct per point and seed, stable
    scenario.write_text(scenario.read_text() + "\n# a comment changes the file\n")
    after_scenario = keys()
    assert not set(after_scenario) & set(first)
    with zipfile.ZipFile(tmp_path / "PitchAxis.fmu", "a") as z:  # still a valid FMU, other bytes
        z.writestr("documentation/note.txt", "rebuilt")
    after_fmu = keys()
    assert not set(after_fmu) & set(after_scenario)
    sweep["metrics"]["m"]["after"] = 0.5  # a metric defined differently is another result too
    assert not set(keys()) & set(after_fmu)


def test_study_function_keys_follow_the_project_it_runs(tmp_path, monkeypatch):
    import zipfile

    from experiments.sweep import plan, shipping

    # a copy of the project's files that a study may use without naming them
    for rel in ("estimator/kf.py", "experiments/out/old/report.py", "fmus/build/PitchAxis.fmu"):
        (tmp_path / rel).parent.mkdir(parents=True, exist_ok=True)
    (tmp_path / "estimator/kf.py").write_text("GAIN = 1\n")
    (tmp_path / "experiments/out/old/report.py").write_text("# an output, not an input\n")
    (tmp_path / "fmus/build/PitchAxis.fmu").write_bytes((ROOT / "fmus/build/PitchAxis.fmu").read_bytes())
    monkeypatch.setattr(plan, "project_hash", lambda: shipping.project_hash(tmp_path))
    sweep = {"run": "tests.experiments.sweep_studies:quadratic", "constants": {"c": 0.0, "arm": "raw"},
             "parameters": {"x": [1.0, 2.0]}}

    def keys():
        return {j["key"] for j in plan.plan_sweep(load_sweep(sweep)).jobs}

    first = keys()
    (tmp_path / "experiments/out/old/report.py").write_text("# rewritten by a study\n")
    assert keys() == first
    (tmp_path / "estimator/kf.py").write_text("GAIN = 2\n")  # the filter it runs changed
    after_code = keys()
    assert not after_code & first
    with zipfile.ZipFile(tmp_path / "fmus/build/PitchAxis.fmu", "a") as z:  # the FMU it opens was rebuilt
        z.writestr("documentation/note.txt", "rebuilt")
    assert not keys() & after_code


@pytest.mark.parametrize("path", sorted((ROOT / "experiments" / "sweeps").glob("*.toml")), ids=lambda p: p.stem)
def test_example_sweeps_are_valid(path):
    sw = load_sweep(path)
    assert sw.runs() and sw.title


def test_names_of_table_columns_are_refused():
    with pytest.raises(SweepError, match="'seed' cannot be a parameter name"):
        load_sweep({"run": "tests.experiments.sweep_studies:quadratic", "parameters": {"seed": [1]}})
    with pytest.raises(SweepError, match="'status' cannot be a metric name"):
        load_sweep({"scenario": SCENARIO, "metrics": {"status": {"function": "rms", "variable": "platform.theta"}}})
