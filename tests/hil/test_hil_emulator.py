"""The firmware emulator, spoken to through the host's link on a real pty."""

from __future__ import annotations

import json
import time

import numpy as np
import pandas as pd
from fmpy import read_model_description

from cosim.hil.link import Link
from cosim.hil.protocol import Direction, ErrorCode, Kind, MsgType, Status, decode_error, decode_telemetry, encode_command


def _telemetry(link: Link, n_out: int, seconds: float):
    """Telemetry and ERROR frames received over ``seconds``."""
    tel, errors = [], []
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        for f in link.receive(end):
            if f.type == MsgType.TELEMETRY:
                tel.append(decode_telemetry(f, n_out))
            elif f.type == MsgType.ERROR:
                errors.append(decode_error(f.payload))
    return tel, errors


def test_channel_list_is_the_fmus_interface(emulator, pitch_axis):
    emu = emulator("--actuator", "u=-12:12")
    link = Link(emu.port)
    try:
        info = link.handshake()
    finally:
        link.close()
    md = read_model_description(str(pitch_axis))
    assert [c.name for c in info.of(Direction.OUT)] == [v.name for v in md.modelVariables if v.causality == "output"]
    assert [c.name for c in info.of(Direction.IN)] == [v.name for v in md.modelVariables if v.causality == "input"]
    units = {v.name: v.unit or "" for v in md.modelVariables}
    assert all(c.unit == units[c.name] for c in info.channels)
    u = next(c for c in info.channels if c.name == "u")
    assert (u.kind, u.min, u.max) == (Kind.ACTUATOR, -12.0, 12.0)
    assert all(c.kind == Kind.ENVIRONMENT for c in info.of(Direction.IN) if c.name != "u")
    assert info.period_us == 1000 and "PitchAxis" in info.device_id


def test_watchdog_switches_the_motor_off_and_clamps_commands(emulator, tmp_path):
    log = tmp_path / "applied.csv"
    emu = emulator("--watchdog", "150", "--log", str(log))
    link = Link(emu.port)
    try:
        info = link.handshake()
        n_in, n_out = len(info.of(Direction.IN)), len(info.of(Direction.OUT))
        i_m = [c.name for c in info.of(Direction.OUT)].index("i_m")
        assert link.request(MsgType.MODE, b"\x01") == ErrorCode.OK
        assert link.request(MsgType.ARM, b"\x01") == ErrorCode.OK
        end = time.monotonic() + 0.3
        driven, errors = [], []
        while time.monotonic() < end:  # 100 V asked, 24 V the amplifier's limit
            link.send(MsgType.COMMAND, encode_command([100.0] + [0.0] * (n_in - 1)))
            for f in link.receive(time.monotonic() + 0.002):
                if f.type == MsgType.TELEMETRY:
                    driven.append(decode_telemetry(f, n_out))
                elif f.type == MsgType.ERROR:
                    errors.append(decode_error(f.payload))
        silent, more = _telemetry(link, n_out, 0.6)  # commands stop
        errors += more
        link.send(MsgType.MODE, b"\x00")
    finally:
        link.close()
    assert any(x.status & Status.CLAMPED for x in driven)
    tel = driven + silent
    tripped = [k for k, x in enumerate(tel) if x.status & Status.WATCHDOG]
    assert tripped, "the watchdog never tripped"
    first = tel[tripped[0]]
    assert not first.status & Status.ARMED
    assert all(x.status & Status.WATCHDOG for x in tel[tripped[0]:])
    assert [e[0] for e in errors] == [ErrorCode.WATCHDOG]
    # it trips 150 ms after the last command (wall clock; seen on the device clock, whose ticks
    # run late by the emulator's scheduling, so give or take 10 %), and not much later
    last_fresh = max(x.t_us for x in tel[: tripped[0]] if not x.status & Status.STALE)
    assert 135_000 <= first.t_us - last_fresh <= 300_000
    # the motor was driven (24 V / 4 ohm less back EMF) and its current is gone 30 ms after the trip
    before = tel[tripped[0] - 1].values[i_m]
    assert before > 1.0
    later = [x for x in tel if x.t_us >= first.t_us + 30_000]
    assert later and abs(later[0].values[i_m]) < 0.2 * before
    end = time.monotonic() + 5
    while not log.is_file() and time.monotonic() < end:  # written when the session stops
        time.sleep(0.02)
    applied = pd.read_csv(log)
    assert applied["u"].max() == 24.0
    assert (applied["u"].iloc[-5:] == 0.0).all()


def test_record_writes_telemetry_that_estimator_identify_reads(emulator, tmp_path, capsys):
    from cosim.hil.__main__ import main as hil_main
    from estimator.cli import main as estimator_main

    emu = emulator("--noise", "n_*", "--seed", "3")
    out = tmp_path / "static.csv"
    assert hil_main(["record", "--port", emu.port, "--duration", "0.6", "--out", str(out), "--no-progress"]) == 0
    df = pd.read_csv(out)
    assert df.columns[0] == "time" and {"i_m", "theta_acc", "status"} <= set(df.columns)
    ticks = np.diff(np.round(df["time"] / 1e-3))  # consecutive ticks (a host stall may drop a few)
    assert len(df) == 600 and (ticks >= 1).all() and (ticks == 1).mean() > 0.95
    assert df["theta_acc"].std() > 0  # the emulator's own sensor noise: a static record, not a constant
    assert not (df["status"] & Status.ARMED).any()
    capsys.readouterr()
    assert estimator_main(["identify", str(out), "--column", "theta_acc", "--rate", "1000", "--order", "1,0,0",
                           "--json"]) == 0
    fit = json.loads(capsys.readouterr().out)
    assert fit["order"] == [1, 0, 0] and np.isclose(fit["sigma2"], df["theta_acc"].var(), rtol=0.1)
    assert hil_main(["record", "--port", str(tmp_path / "nope"), "--duration", "1", "--out", str(tmp_path / "x.csv")]) == 1
    err = capsys.readouterr().err
    assert "cannot open the port" in err and str(tmp_path / "nope") in err


def test_emulator_serves_a_serial_port(pitch_axis):
    """``--port``: the emulator opens a serial device with pyserial; two ptys bridged stand for the cable."""
    import os
    import select
    import subprocess
    import sys
    import threading
    import tty

    ends = [os.openpty() for _ in range(2)]
    for _, s in ends:
        tty.setraw(s)
    (dev_master, dev_slave), (host_master, host_slave) = ends
    stop = threading.Event()

    def cable():
        while not stop.is_set():
            ready, _, _ = select.select([dev_master, host_master], [], [], 0.05)
            for fd in ready:
                os.write(host_master if fd == dev_master else dev_master, os.read(fd, 4096))

    wire = threading.Thread(target=cable, daemon=True)
    wire.start()
    proc = subprocess.Popen([sys.executable, "-m", "cosim.hil.emulator", "--fmu", str(pitch_axis), "--port",
                             os.ttyname(dev_slave), "--baudrate", "115200"], stdout=subprocess.PIPE, text=True)
    try:
        assert proc.stdout.readline().strip() == f"device: {os.ttyname(dev_slave)}"
        link = Link(os.ttyname(host_slave), 115200)
        try:
            info = link.handshake(timeout=10)
            n_out = len(info.of(Direction.OUT))
            first = []
            keep = lambda f: first.append(decode_telemetry(f, n_out)) if f.type == MsgType.TELEMETRY else None  # noqa: E731
            assert link.request(MsgType.MODE, b"\x01", keep=keep) == ErrorCode.OK
            tel, _ = _telemetry(link, n_out, 0.2)
            tel = first + tel
        finally:
            link.close()
        assert len(tel) > 50 and tel[0].t_us == 0
    finally:
        proc.terminate()
        proc.wait(10)
        stop.set()
        wire.join(2)
        for fd in (dev_master, dev_slave, host_master, host_slave):
            os.close(fd)


def test_emulated_line_confirms_the_link_budget(emulator):
    """At 115200 baud the emulator's 13 + 9 channels need 9.72 ms per step (docs/hil-protocol.md):
    at 50 Hz a command makes the next tick, at 125 Hz it cannot (one-tick limit: 103 Hz)."""
    import cosim
    from cosim.hil.budget import budget
    from cosim.slaves.function import FunctionSlave

    assert 50 < budget(13, 9, 115200).max_rate_one_tick < 125
    p50 = {}
    for rate in (50, 125):
        emu = emulator("--rate", str(rate), "--baudrate", "115200", "--watchdog", "1000")
        gen = FunctionSlave("gen", outputs={"u": lambda t, dt, v: 1.0}, direct_feedthrough=False)
        r = cosim.simulate({"experiment": {"stop_time": 1.0, "step_size": 1 / rate},
                            "slaves": {"gen": {"instance": gen}, "dev": {"serial": emu.port}},
                            "connections": [{"from": "gen.u", "to": "dev.u"}]}, progress=False)
        s = r.statistics.per_slave["dev"]
        p50[rate] = s["latency_p50_ms"] * rate / 1e3  # in ticks
        late = s["late_commands"] / r.statistics.steps
        assert late < 0.5 if rate == 50 else late > 0.5
    # the round trip: one tick by design at 50 Hz, two at 125 Hz, where each command misses its
    # tick (at least 1.55 ticks: the wire alone; host load only adds)
    assert 0.75 < p50[50] < 1.5 and 1.55 < p50[125] < 2.5
