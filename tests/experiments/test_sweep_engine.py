"""The sweep engine on real dask clusters: rows, agreement with `cosim run`, failures, resuming."""

from __future__ import annotations

import gc
import hashlib
import math
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from experiments.sweep import SweepError, run_sweep
from experiments.sweep.table import read_runs

ROOT = Path(__file__).resolve().parents[2]
SCENARIO = ROOT / "experiments" / "scenarios" / "pitch_levelling.toml"
STUDIES = "tests.experiments.sweep_studies"

#: A short scenario sweep: 2 gains x 2 seeds of 1 s of the levelling loop.
SCENARIO_SWEEP = {
    "name": "pitch_short", "scenario": str(SCENARIO), "stop_time": 1.0, "seeds": [1, 2], "timeseries": True,
    "parameters": {"controller.kp": [120.0, 240.0]},
    "metrics": {"rms_theta": {"function": "rms", "variable": "platform.theta", "after": 0.5},
                "peak_u": {"function": "max_abs", "variable": "controller.u"},
                "mean_w": {"function": "experiments.metrics:mean", "variable": "platform.w", "before": 0.5}},
}


@pytest.fixture(scope="module")
def cluster():
    """One LocalCluster of 2 workers for the tests that do not test the default cluster itself."""
    from distributed import LocalCluster

    with LocalCluster(n_workers=2, threads_per_worker=1, dashboard_address=":0") as c:
        yield c.scheduler_address


@pytest.fixture(scope="module")
def scenario_table(tmp_path_factory, cluster):
    out = tmp_path_factory.mktemp("sweep") / "pitch_short"
    return out, run_sweep(SCENARIO_SWEEP, scheduler=cluster, out=out, progress=False)


def test_study_function_sweep_gives_one_row_per_point_and_seed(tmp_path, cluster):
    sweep = {"name": "quad", "run": f"{STUDIES}:quadratic", "seeds": 2, "constants": {"c": 1.0},
             "parameters": {"x": {"low": 0.0, "high": 2.0, "num": 3}, "arm": ["raw", "sage_husa", "adaptive"]}}
    df = run_sweep(sweep, scheduler=cluster, out=tmp_path, progress=False)
    assert len(df) == 3 * 3 * 2 and set(df["status"]) == {"ok"}
    assert list(df.columns[:3]) == ["x", "arm", "seed"]
    gains = {"raw": 1.0, "sage_husa": 2.0, "adaptive": 3.0}
    expected = [gains[a] * (x - 1.0) ** 2 + 0.01 * s for x, a, s in zip(df["x"], df["arm"], df["seed"])]
    np.testing.assert_allclose(df["y"], expected, rtol=0, atol=1e-15)
    assert sorted(set(df["seed"])) == [1, 2] and df["worker"].str.startswith("tcp://").all()
    on_disk = pd.read_parquet(tmp_path / "runs.parquet")
    pd.testing.assert_frame_equal(on_disk, df)


def test_scenario_sweep_equals_cosim_run_point_by_point(scenario_table, tmp_path):
    _, df = scenario_table
    assert len(df) == 4 and set(df["status"]) == {"ok"}, df[["status", "error"]]
    for _, row in df.iterrows():
        out = tmp_path / f"kp{row['controller.kp']:g}_s{row['seed']}"
        subprocess.run([sys.executable, "-m", "cosim", "run", str(SCENARIO), "--seed", str(row["seed"]),
                        "--set", f"controller.kp={row['controller.kp']!r}", "--stop-time", "1.0", "--out", str(out),
                        "--no-progress"], check=True, capture_output=True, cwd=ROOT)
        ts = pd.read_csv(out / "pitch_levelling.csv")
        t = ts["time"].to_numpy()
        # independent of experiments.metrics: plain numpy on the CSV that `cosim run` wrote
        rms = math.sqrt(np.mean(ts["platform.theta"].to_numpy()[t >= 0.5] ** 2))
        peak = np.max(np.abs(ts["controller.u"].to_numpy()))
        mean_w = np.mean(ts["platform.w"].to_numpy()[t <= 0.5])
        assert row["rms_theta"] == pytest.approx(rms, rel=1e-12, abs=0)
        assert row["peak_u"] == pytest.approx(peak, rel=1e-12, abs=0)
        assert row["mean_w"] == pytest.approx(mean_w, rel=1e-12, abs=1e-300)
    # the seeds matter and the gains matter (a sweep that ignored --set or --seed would fail here)
    assert df["rms_theta"].nunique() == 4


def test_a_run_that_raises_aborts_hangs_or_kills_its_worker_is_recorded_and_the_others_complete(tmp_path):
    sweep = {"name": "misbehave", "run": f"{STUDIES}:misbehave", "seeds": [7], "timeout": 3.0,
             "parameters": {"x": [0, 1, 2, 3, 4]}}
    df = run_sweep(sweep, workers=2, out=tmp_path, progress=False).set_index("x")
    assert len(df) == 5 and (df["seed"] == 7).all()
    assert df.loc[0, "status"] == "ok" and df.loc[0, "y"] == 7.0
    assert df.loc[1, "status"] == "failed" and df.loc[1, "error"].startswith("ValueError: x = 1 is not allowed")
    assert math.isnan(df.loc[1, "y"])
    assert df.loc[2, "status"] == "failed" and "died during the run: killed by SIGABRT" in df.loc[2, "error"]
    assert df.loc[3, "status"] == "timeout" and "3 s" in df.loc[3, "error"]
    assert df.loc[4, "status"] == "failed" and "KilledWorker" in df.loc[4, "error"]


def test_a_slave_that_aborts_fails_its_run_only(tmp_path, cluster):
    scenario = tmp_path / "ramp.toml"
    scenario.write_text(f'[experiment]\nstop_time = 1.0\nstep_size = 0.01\n[slaves.ramp]\nblock = "{STUDIES}.Ramp"\n'
                        '[slaves.ramp.parameters]\nabort_at = 2.0\n[outputs]\nvariables = ["ramp.y"]\n')
    sweep = {"scenario": str(scenario), "parameters": {"ramp.rate": [1.0, 2.0, 3.0]},
             "metrics": {"y_end": {"function": "final", "variable": "ramp.y"}}}
    df = run_sweep(sweep, scheduler=cluster, out=tmp_path / "out", progress=False).set_index("ramp.rate")
    assert df["status"].tolist() == ["ok", "failed", "ok"]
    assert "killed by SIGABRT" in df.loc[2.0, "error"]
    assert df.loc[1.0, "y_end"] == pytest.approx(1.0, rel=1e-12) and df.loc[3.0, "y_end"] == pytest.approx(3.0, rel=1e-12)


def test_killed_sweep_resumes_with_only_the_missing_runs(tmp_path, cluster):
    log = tmp_path / "calls.log"
    sweep_file = tmp_path / "logged.toml"
    sweep_file.write_text(f'run = "{STUDIES}:logged"\nseeds = 2\n[constants]\nlog = "{log.as_posix()}"\ntag = 1\n'
                          '[parameters]\nx = [0, 1, 2, 3, 4, 5]\n')
    out = tmp_path / "out"
    cmd = [sys.executable, "-m", "experiments.sweep", "run", str(sweep_file), "--workers", "2", "--out", str(out),
           "--no-progress", "--no-summary"]
    proc = subprocess.Popen(cmd, cwd=ROOT, start_new_session=True, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    journal = out / "runs.jsonl"
    deadline = time.monotonic() + 120
    while not (journal.is_file() and len(journal.read_text().splitlines()) >= 4):
        assert proc.poll() is None, proc.stderr.read().decode()
        assert time.monotonic() < deadline, "the sweep recorded no runs"
        time.sleep(0.05)
    os.killpg(proc.pid, signal.SIGKILL)  # the CLI, its LocalCluster and the run processes at once
    proc.wait()
    proc.stderr.close()
    before = {r["key"]: r for r in read_runs(out)}
    assert 4 <= len(before) < 12
    calls_before = len(log.read_text().splitlines())
    df = run_sweep(sweep_file, scheduler=cluster, out=out, progress=False)
    assert len(df) == 12 and set(df["status"]) == {"ok"}
    np.testing.assert_array_equal(df["y"], df["x"] * 10.0 + df["seed"])
    assert len(log.read_text().splitlines()) - calls_before == 12 - len(before)  # only the missing ones ran
    for key, row in before.items():  # and the recorded ones were kept as they were
        assert df.set_index("key").loc[key, "wall_s"] == row["wall_s"]
    # a second run has nothing left to do; a changed constant is part of the key, so everything runs again
    run_sweep(sweep_file, scheduler=cluster, out=out, progress=False)
    assert len(log.read_text().splitlines()) - calls_before == 12 - len(before)
    sweep_file.write_text(sweep_file.read_text().replace("seeds = 2", "seeds = 1").replace("tag = 1", "tag = 2"))
    again = run_sweep(sweep_file, scheduler=cluster, out=out, progress=False)
    assert len(again) == 6 and len(log.read_text().splitlines()) - calls_before == 12 - len(before) + 6
    assert pd.read_parquet(out / "runs.parquet")["key"].tolist() == again["key"].tolist()  # stale rows dropped


@pytest.fixture
def separate_cluster(tmp_path):
    """`dask scheduler` + `dask worker` as their own processes, in a scratch folder outside the repo."""
    scratch = tmp_path / "cluster"
    scratch.mkdir()
    dask_cli = Path(sys.executable).with_name("dask")
    env = {**os.environ, "GYROCOSIM_SWEEP_CACHE": str(scratch / "cache")}
    env.pop("PYTHONPATH", None)
    sched_file = scratch / "scheduler.json"
    procs = [subprocess.Popen([str(dask_cli), "scheduler", "--scheduler-file", str(sched_file), "--port", "0",
                               "--dashboard-address", ":0"], cwd=scratch, env=env, stdout=subprocess.DEVNULL,
                              stderr=subprocess.DEVNULL)]
    try:
        deadline = time.monotonic() + 60
        while not sched_file.is_file():
            assert time.monotonic() < deadline and procs[0].poll() is None, "dask scheduler did not start"
            time.sleep(0.1)
        procs.append(subprocess.Popen([str(dask_cli), "worker", "--scheduler-file", str(sched_file), "--nworkers", "2",
                                       "--nthreads", "1", "--local-directory", str(scratch / "work"), "--no-dashboard"],
                                      cwd=scratch, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL))
        from distributed import Client

        with Client(scheduler_file=str(sched_file)) as client:
            client.wait_for_workers(2, timeout=60)
            yield client.scheduler.address, scratch
    finally:  # workers first: a worker whose scheduler is gone first retries to reach it
        for p in reversed(procs):
            p.terminate()
            try:
                p.wait(timeout=30)
            except subprocess.TimeoutExpired:
                p.kill()
                p.wait()


def test_separate_scheduler_and_workers_give_the_same_table(scenario_table, separate_cluster, tmp_path):
    address, scratch = separate_cluster
    _, local = scenario_table
    remote = run_sweep(SCENARIO_SWEEP, scheduler=address, out=tmp_path / "remote", progress=False)
    columns = ["controller.kp", "seed", "rms_theta", "peak_u", "mean_w", "status", "key"]
    pd.testing.assert_frame_equal(remote[columns], local[columns])
    # the workers ran the shipped copies, cached by content hash, not the client's files
    cached = {p.name for p in (scratch / "cache").iterdir()}
    scenario_hash = hashlib.sha256(SCENARIO.read_bytes()).hexdigest()
    fmu_hashes = {hashlib.sha256((ROOT / "fmus" / "build" / f"{n}.fmu").read_bytes()).hexdigest()
                  for n in ("PitchAxis", "AircraftDisturbance")}
    assert {f"{scenario_hash}.toml", *(f"{h}.fmu" for h in fmu_hashes)} <= cached


def test_each_runs_time_series_is_kept_on_request(scenario_table):
    from cosim import load_result

    out, df = scenario_table
    for _, row in df.iterrows():
        result = load_result(out / "timeseries" / f"{row['key']}.parquet")
        assert result.info["seed"] == row["seed"] and result.parameters["controller.kp"] == row["controller.kp"]
        theta = result["platform.theta"][result.time >= 0.5]
        assert row["rms_theta"] == pytest.approx(math.sqrt(np.mean(theta**2)), rel=1e-12)


def test_summary_writes_statistics_over_seeds_and_plots(scenario_table):
    from scipy import stats

    from experiments.sweep.summary import point_statistics, summarize

    out, df = scenario_table
    text = summarize(out).read_text()
    st = point_statistics(df, ["controller.kp"], "rms_theta").set_index("controller.kp")
    for kp, g in df.groupby("controller.kp"):
        y = g["rms_theta"].to_numpy()
        low, high = stats.t.interval(0.95, len(y) - 1, loc=y.mean(), scale=stats.sem(y))
        assert st.loc[kp, ["mean", "ci_low", "ci_high"]].tolist() == pytest.approx([y.mean(), low, high], rel=1e-12)
    best = st["mean"].idxmin()
    assert f"| {best:.4g} | 2 | {st.loc[best, 'mean']:.4g} |" in text  # the best point is listed first
    for png in ("rms_theta__controller.kp.png", "peak_u__controller.kp.png", "mean_w__controller.kp.png"):
        assert f"]({png})" in text and (out / png).stat().st_size > 10_000


def test_command_line_refuses_a_bad_sweep_in_one_line(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text(f'scenario = "{SCENARIO.as_posix()}"\n[parameters]\n"controller.kpp" = [1.0]\n'
                   '[metrics]\nm = { function = "rms", variable = "platform.theta" }\n')
    r = subprocess.run([sys.executable, "-m", "experiments.sweep", "run", str(bad), "--out", str(tmp_path / "o")],
                       capture_output=True, text=True, cwd=ROOT)
    assert r.returncode == 2 and "Traceback" not in r.stderr
    assert r.stderr.strip() == (f"error: {bad}:3: parameter 'controller.kpp': block cosim.blocks.pid.PID has no "
                                "parameter or input 'kpp'; did you mean 'kp'?")
    assert not (tmp_path / "o").exists()  # refused before anything ran or was written
    r = subprocess.run([sys.executable, "-m", "experiments.sweep", "summary", str(tmp_path)], capture_output=True,
                       text=True, cwd=ROOT)
    assert r.returncode == 2 and "is not a sweep folder" in r.stderr and "Traceback" not in r.stderr


def test_sweep_on_a_tls_cluster_with_dask_security(tmp_path):
    from distributed import Client, LocalCluster
    from distributed.security import Security

    if shutil.which("openssl") is None:
        pytest.fail("openssl is needed to make the test certificate")
    cert, key = tmp_path / "cert.pem", tmp_path / "key.pem"
    subprocess.run(["openssl", "req", "-x509", "-newkey", "rsa:2048", "-nodes", "-keyout", str(key), "-out", str(cert),
                    "-days", "1", "-subj", "/CN=localhost"], check=True, capture_output=True)
    pem = {"tls_ca_file": str(cert), "require_encryption": True}
    for role in ("scheduler", "worker", "client"):
        pem[f"tls_{role}_cert"], pem[f"tls_{role}_key"] = str(cert), str(key)
    security = Security(**pem)
    sweep = {"name": "tls", "run": f"{STUDIES}:quadratic", "constants": {"c": 0.0, "arm": "raw"},
             "parameters": {"x": [1.0, 2.0]}}
    with LocalCluster(n_workers=1, threads_per_worker=1, protocol="tls://", security=security,
                      dashboard_address=":0") as cluster:
        assert cluster.scheduler_address.startswith("tls://")
        with pytest.raises(SweepError, match="cannot connect to the dask scheduler at tls://"):  # no certificates
            run_sweep(sweep, scheduler=cluster.scheduler_address, out=tmp_path / "no", progress=False,
                      security=Security())
        # the Client that failed is closed now, in this thread, not later by the garbage collector in
        # whatever thread it runs (there it can starve the next Client's IO loop of its 10 s start)
        assert all(c.status == "closed" for c in gc.get_objects() if isinstance(c, Client))
        df = run_sweep(sweep, scheduler=cluster.scheduler_address, out=tmp_path / "out", progress=False,
                       security=Security(tls_ca_file=str(cert), tls_client_cert=str(cert), tls_client_key=str(key),
                                         require_encryption=True))
    assert df["y"].tolist() == [1.01, 4.01] and df["worker"].str.startswith("tls://").all()
