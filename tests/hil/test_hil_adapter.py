"""The serial adapter on real pseudo-terminals against a scripted device: damage, silence, closing."""

from __future__ import annotations

import json
import os
import random
import subprocess
import sys
import threading
import time

import numpy as np
import pytest

import cosim
from cosim.errors import ScenarioError, SlaveError
from cosim.slaves.function import FunctionSlave
from tests.hil.conftest import LEVELLING, PITCH_AXIS, ROOT

STEP = 0.001


def _stopped(dev, timeout: float = 2.0) -> bool:
    """Wait until the device thread has read the adapter's disarm and stop (it runs on its own)."""
    end = time.monotonic() + timeout
    while time.monotonic() < end and dev.received[-2:] != [0x12, 0x11]:
        time.sleep(0.01)
    return dev.received[-2:] == [0x12, 0x11]


def _scenario(port: str, stop: float = 0.4, **serial) -> dict:
    gen = FunctionSlave("gen", outputs={"u": lambda t, dt, v: 10.0 * np.sin(20 * t)}, direct_feedthrough=False)
    return {
        "experiment": {"stop_time": stop, "step_size": STEP},
        "slaves": {"gen": {"instance": gen}, "dev": {"serial": port, **serial}},
        "connections": [{"from": "gen.u", "to": "dev.u"}],
        "outputs": {"variables": ["dev.y", "dev.link_late", "gen.u"]},
    }


def _check_values(r, step=STEP):
    """Every row holds the device clock of its own time, or (link_late) an earlier one."""
    t, y, late = r.time, np.asarray(r["dev.y"]), np.asarray(r["dev.link_late"])
    on_time = late == 0
    assert np.allclose(y[on_time], t[on_time], atol=1e-6, rtol=0)
    # a held value is an older sample of the clock, never a value from a damaged frame
    held = ~on_time
    assert np.all(np.isclose(np.round(y[held] / step) * step, y[held], atol=1e-6) & (y[held] < t[held]))
    return on_time


def test_clean_link_counts_nothing_and_measures_latency(fake_device):
    dev = fake_device()
    r = cosim.simulate(_scenario(dev.port), progress=False)
    assert _stopped(dev)
    on_time = _check_values(r)
    s = r.statistics.per_slave["dev"]
    assert s["corrupt_frames"] == s["dropped_frames"] == s["duplicated_frames"] == 0
    assert s["late_frames"] == int((~on_time).sum())
    assert on_time.mean() > 0.2  # enough on-time rows for the value check to mean something, even under load
    assert 0 < s["latency_p50_ms"] <= s["latency_p90_ms"] <= s["latency_p99_ms"] <= s["latency_max_ms"]
    # one command per step with the generator's values (float32), then the zero of the stop
    cmds = [u for _, (u, _) in dev.commands]
    assert len(cmds) == len(r.time)
    assert np.allclose(cmds[:-1], 10 * np.sin(20 * STEP * np.arange(len(cmds) - 1)), atol=1e-5)
    assert cmds[-1] == 0.0 and dev.received[-2:] == [0x12, 0x11]  # then disarm, idle


def test_damaged_stream_is_counted_never_accepted_and_resynced(fake_device):
    rng = random.Random(7)
    faults: list[tuple[int, str]] = []
    held: list[bytes] = []

    def mangle(n, f):
        if n < 5:
            return f
        kind = ("flip", "truncate", "garbage", "duplicate", "burst", None, None, None)[n % 8]
        if kind:
            faults.append((n, kind))
        if kind == "flip":
            b = bytearray(f)
            bit = rng.randrange(16, 8 * len(b))  # keep the sync pair: the CRC must catch it
            b[bit // 8] ^= 1 << bit % 8
            return bytes(b)
        if kind == "truncate":
            return f[: rng.randrange(3, len(f) - 1)]
        if kind == "garbage":
            return rng.randbytes(rng.randrange(1, 30)) + f
        if kind == "duplicate":
            return f + f
        if kind == "burst":  # hold this frame back and send it with the next one
            held.append(f)
            return b""
        out = b"".join(held) + f
        held.clear()
        return out

    dev = fake_device(mangle=mangle)
    r = cosim.simulate(_scenario(dev.port, stop=0.5), progress=False)
    on_time = _check_values(r)
    s = r.statistics.per_slave["dev"]
    # the device keeps streaming after the run: count the faults among the frames the host read
    read = [kind for n, kind in faults if n * STEP <= r.time[-1] - 0.005]
    assert s["corrupt_frames"] >= read.count("flip") + read.count("truncate")
    assert s["dropped_frames"] >= read.count("flip") + read.count("truncate")
    assert s["duplicated_frames"] >= read.count("duplicate") > 0
    # resync: after each damaged frame the next good one is taken (most rows are on time)
    assert on_time.mean() > 0.3
    assert r.info["status"] == "completed"


def test_silent_device_stops_the_run_with_zero_command_and_results(fake_device):
    dev = fake_device(silent_after=150)
    with pytest.raises(SlaveError) as err:
        cosim.simulate(_scenario(dev.port, stop=2.0, link_timeout=0.2), progress=False)
    e = err.value
    text = str(e)
    assert dev.port in text and "link timeout" in text and "last received: TELEMETRY frame" in text
    assert 0.14 < e.time < 1.0
    assert e.result is not None and 0.1 < e.result.time[-1] <= e.time + STEP
    # after the failure the device got a zero actuator command, a disarm and a stop
    assert _stopped(dev)
    assert dev.commands[-1][1][0] == 0.0


def test_pty_closed_mid_run_is_a_clear_error_with_saved_results(fake_device):
    dev = fake_device()
    threading.Timer(0.25, dev.hang_up).start()
    with pytest.raises(SlaveError) as err:
        cosim.simulate(_scenario(dev.port, stop=3.0), progress=False)
    text = str(err.value)
    assert dev.port in text and "the port closed or failed" in text and "last received: TELEMETRY" in text
    assert err.value.result is not None and 0.1 < err.value.result.time[-1] < 1.0
    assert err.value.result.info["status"] == "failed"


def test_unknown_channel_is_refused_before_the_run(fake_device):
    dev = fake_device()
    sc = _scenario(dev.port)
    sc["connections"] = [{"from": "gen.u", "to": "dev.uu"}]
    with pytest.raises(ScenarioError, match=r"dev.uu: the device on .* \(fake\) has no channel 'uu'.*did you mean 'u'"):
        cosim.simulate(sc, progress=False)
    sc = _scenario(dev.port, like=PITCH_AXIS)
    sc["outputs"]["variables"].append("dev.theta")
    with pytest.raises(ScenarioError, match=r"PitchAxis.fmu has it; the device does not"):
        cosim.simulate(sc, progress=False)
    sc = _scenario(dev.port)
    sc["slaves"]["dev"]["parameters"] = {"phi0": 0.1}
    with pytest.raises(ScenarioError, match=r"has no parameter 'phi0'"):
        cosim.simulate(sc, progress=False)
    assert 0x11 not in dev.received  # never started streaming
    other = fake_device(inputs=(("u", 1), ("tau_d", 2)))  # the fake's command channels are in V
    with pytest.raises(ScenarioError, match=r"channel 'tau_d' of the device on .* is in 'V', PitchAxis.fmu has it in 'N.m'"):
        cosim.simulate(_scenario(other.port, like=PITCH_AXIS), progress=False)


def test_parameters_reach_the_device(fake_device):
    dev = fake_device()
    sc = _scenario(dev.port, stop=0.05)
    sc["slaves"]["dev"]["parameters"] = {"k": 2.5}
    cosim.simulate(sc, progress=False)
    assert dev.params == {0: 2.5}


def test_cli_hil_flag_runs_the_shipped_scenario(emulator, tmp_path):
    emu = emulator("--watchdog", "5000")  # a loaded test machine may stall the host past 100 ms
    cmd = [sys.executable, "-m", "cosim", "run", str(LEVELLING), "--hil", f"platform={emu.port}", "--stop-time", "0.5",
           "--out", str(tmp_path), "--no-progress"]
    p = subprocess.run(cmd, capture_output=True, text=True, cwd=ROOT, timeout=60)
    assert p.returncode == 0, p.stderr
    # the device takes values only: the base acceleration the FMU ramped its rate with is dropped, by name
    assert "derivative connection aircraft.dq_b -> d1 platform.der(theta_b)" in p.stderr and "dropped" in p.stderr
    stats = json.loads((tmp_path / "pitch_levelling.json").read_text())["statistics"]["per_slave"]["platform"]
    assert stats["corrupt_frames"] == 0 and stats["latency_samples"] > 0 and "late_frames" in stats
    assert "corrupt_frames 0" in p.stdout
    bad = subprocess.run([*cmd[:5], "--hil", f"platfrom={emu.port}", "--stop-time", "0.1"], capture_output=True,
                         text=True, cwd=ROOT, timeout=60)
    assert bad.returncode == 2 and "no FMU slave 'platfrom'; did you mean 'platform'" in bad.stderr


def test_cli_device_gone_mid_run_saves_the_results(emulator, tmp_path):
    emu = emulator("--watchdog", "5000")
    cmd = [sys.executable, "-m", "cosim", "run", str(LEVELLING), "--hil", f"platform={emu.port}", "--stop-time", "5",
           "--out", str(tmp_path), "--no-progress"]
    p = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=ROOT)
    time.sleep(2.0)
    emu.stop()  # the emulator exits: its pty closes under the running master
    _, err = p.communicate(timeout=60)
    assert p.returncode == 1, err
    assert f"port {emu.port}" in err and "last received: TELEMETRY frame" in err
    assert "results recorded up to t = " in err and (tmp_path / "pitch_levelling.csv").is_file()
    saved = cosim.load_result(tmp_path / "pitch_levelling.csv")
    assert 0.1 < saved.time[-1] < 5.0


def test_a_port_where_nothing_answers_is_refused_before_the_run(tmp_path):
    import pty

    master, slave = pty.openpty()
    try:
        with pytest.raises(ScenarioError, match=r"handshake: no complete answer to HELLO within 2 s \(got nothing\)"):
            cosim.simulate(_scenario(os.ttyname(slave)), progress=False)
    finally:
        os.close(master)
        os.close(slave)
    with pytest.raises(ScenarioError, match=r"cannot open the port"):
        cosim.simulate(_scenario(str(tmp_path / "ttyUSB9")), progress=False)


def test_toml_scenario_errors_name_the_line(fake_device, tmp_path):
    dev = fake_device()
    toml = tmp_path / "bench.toml"
    toml.write_text(f"""[experiment]
stop_time = 0.1
step_size = 0.001

[slaves.dev]
serial = "{dev.port}"

[slaves.gen]
block = "cosim.blocks.noise.WhiteNoise"
parameters = {{ sigma = 1.0, names = ["n"] }}

[[connections]]
from = "gen.n"
to = "dev.dd"
""")
    with pytest.raises(ScenarioError, match=rf"^{toml}:13: connection to dev.dd: .* no channel 'dd'; did you mean 'd'"):
        cosim.simulate(toml, progress=False)
    toml.write_text(toml.read_text().replace('serial = "', 'like = "x.fmu"\nfmu_typo = "').replace("dev.dd", "dev.d"))
    with pytest.raises(ScenarioError, match=r"unknown key 'fmu_typo'"):
        cosim.simulate(toml, progress=False)


def test_delayed_inputs_act_one_step_late():
    from cosim.hil.delay import DelayedInputs

    ramp = FunctionSlave("ramp", outputs={"r": lambda t, dt, v: round(t / STEP) + 1.0}, direct_feedthrough=False)
    echo = DelayedInputs(FunctionSlave("echo", inputs={"x": -1.0}, outputs={"y": lambda t, dt, v: v["x"]}))
    r = cosim.simulate({"experiment": {"stop_time": 0.01, "step_size": STEP},
                        "slaves": {"ramp": {"instance": ramp}, "echo": {"instance": echo}},
                        "connections": [{"from": "ramp.r", "to": "echo.x"}],
                        "outputs": {"variables": ["ramp.r", "echo.y"]}}, progress=False)
    r_k, y = np.asarray(r["ramp.r"]), np.asarray(r["echo.y"])
    # without the delay the echo would repeat the ramp's row (Gauss-Seidel); with it, the row before,
    # and its start value over the first step
    assert y[1] == -1.0
    assert np.array_equal(y[2:], r_k[1:-1])
