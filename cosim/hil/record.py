"""Recording mode: stream a device's raw telemetry to CSV or Parquet, actuators disarmed.

The file has ``time`` (device clock, s), one column per telemetry channel (named as the
device names them) and the ``status`` word, ready for ``python -m estimator identify FILE
--column theta_acc --rate <1/period>``.
"""

from __future__ import annotations

import logging
import time
from pathlib import Path

import numpy as np

from cosim.hil.link import Link, LinkError
from cosim.hil.protocol import Direction, ErrorCode, MsgType, decode_telemetry

__all__ = ["record"]

log = logging.getLogger(__name__)

HEARTBEAT_S = 0.05


def record(port: str, duration: float, out: str | Path, *, baudrate: int = 921600, link_timeout: float = 0.5,
           progress: bool = True) -> Path:
    """Record ``duration`` seconds of device time from ``port`` into ``out`` (``.csv`` or ``.parquet``).

    Returns
    -------
    Path
        The file written (also when the link fails part-way: what was received is kept,
        and :class:`~cosim.hil.link.LinkError` is raised afterwards).
    """
    import pandas as pd
    from tqdm import tqdm

    out = Path(out)
    if out.suffix not in (".csv", ".parquet"):
        raise ValueError(f"{out}: the output must end in .csv or .parquet")
    link = Link(port, baudrate)
    rows: list[tuple] = []
    failure: LinkError | None = None
    try:
        info = link.handshake()
        names = [c.name for c in info.of(Direction.OUT)]
        n_out = len(names)
        n_total = max(1, round(duration * 1e6 / info.period_us))
        bar = tqdm(total=n_total, unit="frame", desc="record", disable=not progress)

        def keep(f) -> None:
            if f.type == MsgType.TELEMETRY and len(rows) < n_total:
                tel = decode_telemetry(f, n_out)
                rows.append((tel.t_us, *tel.values, tel.status))
                bar.update(1)

        code = link.request(MsgType.MODE, b"\x01", keep=keep)  # the first frames may come with the ACK
        if code != ErrorCode.OK:
            raise LinkError(port, f"the device refused to stream: {ErrorCode.NAMES.get(code, code)}")
        next_beat = time.monotonic()
        try:
            while len(rows) < n_total:
                now = time.monotonic()
                if now >= next_beat:
                    link.send(MsgType.HEARTBEAT)
                    next_beat = now + HEARTBEAT_S
                for f in link.receive(min(next_beat, now + link_timeout)):
                    keep(f)
                if time.monotonic() - link.last_rx_time > link_timeout:
                    raise LinkError(port, f"no valid frame for {link_timeout:g} s (link timeout)", link.last_text)
        finally:
            bar.close()
    except LinkError as exc:
        failure = exc
    finally:
        if not link.closed:
            try:
                link.send(MsgType.MODE, b"\x00")
            except LinkError:
                pass
            link.close()
    if failure is not None and not rows:
        raise failure
    t_us = np.array([r[0] for r in rows], dtype=np.int64)
    t_us += np.concatenate([[0], np.cumsum(np.diff(t_us) < -(1 << 31))]) << 32  # the u32 clock wraps after 71.6 min
    df = pd.DataFrame([r[1:-1] for r in rows], columns=names)
    df.insert(0, "time", (t_us - t_us[0]) / 1e6)
    df["status"] = [r[-1] for r in rows]
    out.parent.mkdir(parents=True, exist_ok=True)
    if out.suffix == ".csv":
        df.to_csv(out, index=False, float_format="%.9g")
    else:
        df.to_parquet(out, index=False)
    log.info("wrote %d frames to %s", len(df), out)
    if failure is not None:
        raise LinkError(port, f"{failure.reason}; the {len(df)} frames received before are saved in {out}", failure.last)
    return out
