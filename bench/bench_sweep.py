"""Benchmark of the sweep engine (``python -m bench sweep``).

1. Throughput: runs per minute of the example Monte Carlo (``experiments/sweeps/levelling_monte_carlo.toml``,
   10 s levelling runs) on a LocalCluster of 1 and of 2 workers, and the scaling ratio. Both clusters
   are started and warmed up first (worker start-up and the run processes' imports are not counted);
   the repeats alternate 1 and 2 workers so machine load hits both alike. Target: ratio >= 1.8 on 2 cores.
2. Memory: resident set size of one worker — the dask worker process and its run process — after 10
   runs and after 1,000 runs of the same Monte Carlo (1 s runs). Target: growth < 10 %.
"""

from __future__ import annotations

import logging
import statistics
import tempfile
import time
import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
MONTE_CARLO = ROOT / "experiments" / "sweeps" / "levelling_monte_carlo.toml"
RUNS = 40          # per timed sweep
REPEATS = 3
MEMORY_RUNS = (10, 1000)


def _sweep(seeds: list[int], short: bool = False) -> dict:
    """The example Monte Carlo with these seeds; ``short``: 1 s runs with one whole-run metric."""
    data = tomllib.loads(MONTE_CARLO.read_text())
    data.update(seeds=seeds, base_dir=str(MONTE_CARLO.parent), name="bench_monte_carlo")
    if short:
        data.update(stop_time=1.0, metrics={"rms_theta": {"function": "rms", "variable": "platform.theta"}})
    return data


def _rss_kib(pid: int | str) -> int:
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1])
    raise RuntimeError(f"no VmRSS for pid {pid}")


def _run_processes() -> list[str]:
    """On a worker: the pids of its run processes (its children running experiments.sweep.isolation)."""
    import os

    children = []
    for task in Path(f"/proc/{os.getpid()}/task").iterdir():
        children += (task / "children").read_text().split()
    return [c for c in children if b"experiments.sweep.isolation" in Path(f"/proc/{c}/cmdline").read_bytes()]


def _cpu_s(pid: int | str) -> float:
    """User + system CPU seconds of a live process."""
    import os

    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def _worker_memory() -> dict:
    """On a worker: its own RSS and that of its run process."""
    import os

    return {"worker_kib": _rss_kib(os.getpid()), "run_process_kib": [_rss_kib(c) for c in _run_processes()]}


def _worker_cpu() -> dict:
    """On a worker: CPU seconds of the worker process and of its run processes."""
    import os

    return {"worker": _cpu_s(os.getpid()), "runs": sum(_cpu_s(c) for c in _run_processes())}


def _cpu(cluster) -> dict:
    """CPU seconds so far of this process (client and LocalCluster scheduler), the workers and the run processes."""
    from distributed import Client

    with Client(cluster) as client:
        per_worker = client.run(_worker_cpu).values()
    import os

    return {"client_scheduler": _cpu_s(os.getpid()), "workers": sum(w["worker"] for w in per_worker),
            "runs": sum(w["runs"] for w in per_worker)}


def _throughput(tmp: Path) -> dict:
    from distributed import LocalCluster

    from experiments.sweep import run_sweep

    clusters = {n: LocalCluster(n_workers=n, threads_per_worker=1, dashboard_address=":0", silence_logs=logging.ERROR)
                for n in (1, 2)}
    rates: dict[int, list[float]] = {1: [], 2: []}
    run_wall: list[float] = []  # one run's own time on its worker (1 worker)
    cpu: list[dict] = []  # CPU seconds per run by process kind (1 worker)
    seed = 1
    try:
        for n, cluster in clusters.items():  # warm-up: start every worker's run process
            run_sweep(_sweep(list(range(seed, seed + 2 * n))), scheduler=cluster.scheduler_address,
                      out=tmp / f"warm{n}", progress=False)
            seed += 2 * n
        for r in range(REPEATS):
            for n, cluster in clusters.items():
                before = _cpu(cluster) if n == 1 else None
                t0 = time.perf_counter()
                df = run_sweep(_sweep(list(range(seed, seed + RUNS))), scheduler=cluster.scheduler_address,
                               out=tmp / f"rep{r}_{n}", progress=False)
                elapsed = time.perf_counter() - t0
                assert (df["status"] == "ok").all(), df.loc[df["status"] != "ok", "error"].tolist()
                rates[n].append(RUNS / elapsed * 60.0)
                if n == 1:
                    run_wall.append(float(df["wall_s"].median()))
                    after = _cpu(cluster)
                    cpu.append({k: (after[k] - before[k]) / RUNS for k in after})
                seed += RUNS
    finally:
        for c in clusters.values():
            c.close()
    ratios = [b / a for a, b in zip(rates[1], rates[2])]
    overhead = [60.0 / r - w for r, w in zip(rates[1], run_wall)]
    return {"runs": RUNS, "repeats": REPEATS, "runs_per_min": {str(n): v for n, v in rates.items()},
            "scaling_ratios": ratios, "run_wall_s": run_wall, "overhead_s": overhead, "cpu_per_run_s": cpu}


def _memory(tmp: Path) -> dict:
    from distributed import Client, LocalCluster

    from experiments.sweep import run_sweep

    out = {}
    with LocalCluster(n_workers=1, threads_per_worker=1, dashboard_address=":0",
                      silence_logs=logging.ERROR) as cluster, Client(cluster) as client:
        for n in MEMORY_RUNS:  # the second sweep resumes the first: it runs the seeds not done yet
            t0 = time.perf_counter()
            df = run_sweep(_sweep(list(range(1, n + 1)), short=True), scheduler=cluster.scheduler_address,
                           out=tmp / "memory", progress=False)
            assert len(df) == n and (df["status"] == "ok").all()
            (mem,) = client.run(_worker_memory).values()
            out[str(n)] = {**mem, "wall_s": time.perf_counter() - t0}
    return out


def _mid(values: list[float]) -> str:
    return f"{statistics.median(values):.3g} (min {min(values):.3g}, max {max(values):.3g})"


def run() -> dict:
    import os

    load = [os.getloadavg()[0]]  # the machine is shared: the ratio means little when it is loaded
    with tempfile.TemporaryDirectory(prefix="bench_sweep_") as tmp:
        tp = _throughput(Path(tmp))
        load.append(os.getloadavg()[0])
        mem = _memory(Path(tmp))
    first, last = (mem[str(n)] for n in MEMORY_RUNS)
    growth = {"worker": last["worker_kib"] / first["worker_kib"] - 1.0}
    if first["run_process_kib"] and last["run_process_kib"]:
        growth["run_process"] = last["run_process_kib"][0] / first["run_process_kib"][0] - 1.0
    summary = [
        f"example Monte Carlo ({RUNS} runs of 10 s per sweep, median of {REPEATS} interleaved repeats, min-max): "
        f"{_mid(tp['runs_per_min']['1'])} runs/min with 1 worker, {_mid(tp['runs_per_min']['2'])} with 2",
        f"scaling ratio 2 workers / 1 worker: {_mid(tp['scaling_ratios'])} (target >= 1.8 on 2 cores; "
        f"1-min load average {load[0]:.1f} before, {load[1]:.1f} after, on {os.cpu_count()} cores)",
        f"1 worker: a run takes {_mid(tp['run_wall_s'])} s on the worker; the sweep adds {_mid(tp['overhead_s'])} s "
        "per run (dask task, pipe to the run process, metrics, journal)",
        "CPU seconds per run (1 worker): run process {}, dask worker {}, client + scheduler {}: the engine's "
        "share of the CPU is what limits scaling on idle cores".format(
            *(_mid([c[k] for c in tp["cpu_per_run_s"]]) for k in ("runs", "workers", "client_scheduler"))),
        f"one worker's RSS after {MEMORY_RUNS[0]} and {MEMORY_RUNS[1]} runs (1 s each): dask worker "
        f"{first['worker_kib'] / 1024:.1f} -> {last['worker_kib'] / 1024:.1f} MiB ({100 * growth['worker']:+.1f} %)"
        + (f", run process {first['run_process_kib'][0] / 1024:.1f} -> {last['run_process_kib'][0] / 1024:.1f} MiB "
           f"({100 * growth['run_process']:+.1f} %)" if "run_process" in growth else ", run process not found")
        + " (target: growth < 10 %)",
    ]
    return {"throughput": tp, "memory": mem, "growth": growth, "load_average": load, "summary": summary}
