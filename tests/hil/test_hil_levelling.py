"""The shipped levelling scenario against the emulated platform, compared with simulation."""

from __future__ import annotations

import numpy as np
import pytest

from cosim.hil.emulated import compare_levelling
from tests.hil.conftest import LEVELLING


def _first_below(t, theta, deg):
    return t[np.argmax(np.abs(np.degrees(theta)) < deg)]


@pytest.fixture(scope="module")
def levelling(pitch_axis):
    """One full-length emulated run (10 s in real time) beside the FMU-only, delayed and replayed runs."""
    # watchdog and link timeout long enough for a starved host
    return compare_levelling(LEVELLING, ("--watchdog", "5000"), link_timeout=5.0)


def _healthy(c) -> bool:
    """The host was never starved of the CPU for long."""
    return c.statistics["per_slave"]["platform"]["latency_max_ms"] < 50


def test_emulated_levelling_differs_from_the_fmu_only_by_the_link_timing(levelling):
    c = levelling
    link = c.statistics["per_slave"]["platform"]
    # frames are lost only when the host stalls so long that the device's transmit buffer fills
    assert link["corrupt_frames"] <= link["dropped_frames"]
    assert link["dropped_frames"] == 0 or not _healthy(c)
    assert c.statistics["steps"] == 10_000 and 0.9 < c.statistics["real_time_factor"] < 1.02
    # everything but timing is exact: where telemetry was on time, the host's record equals the
    # device's trajectory, fmpy's simulate_fmu driven by the inputs the device logged as applied
    # (float32 on the link); so the whole difference from the FMU-only run is the latency
    on_time = c.difference("hil", "replay", rows="on_time")
    assert on_time.size > 0.3 * len(c.results["hil"].time)
    assert np.abs(on_time).max() < 1e-6
    # the latency by design (one tick) costs less than the latency the run had (late commands add)
    assert c.rms("delayed", "fmu") <= c.rms("replay", "fmu") * (1 + 1e-3)


def test_emulated_platform_levels_like_the_fmu_only_run(levelling):
    c = levelling
    t, th_fmu = c.series("fmu")
    _, th_hil = c.series("hil")
    steady = t > 1
    rms_fmu, rms_hil = (np.sqrt(np.mean(th[steady] ** 2)) for th in (th_fmu, th_hil))
    assert np.degrees(rms_fmu) < 0.5
    if not _healthy(c):  # a stalled host leaves the platform on an old command: levelling is not comparable
        pytest.skip(f"not comparable: the host stalled (latency max "
                    f"{c.statistics['per_slave']['platform']['latency_max_ms']:.0f} ms)")
    # it levels like the FMU-only run: below 0.1 deg at the same time (+-50 ms), about 0.5 s
    assert abs(_first_below(t, th_hil, 0.1) - _first_below(t, th_fmu, 0.1)) <= 0.05
    # then both wander with the sensor noise, which late commands reshuffle: same size, not same path
    assert 0.5 < rms_hil / rms_fmu < 2.0
