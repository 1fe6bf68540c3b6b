"""FMU slaves: CS vs ME vs the analytic solution, split-vs-monolithic convergence orders,
FMI 2 vs FMI 3, and an FMU failing mid-run."""

from __future__ import annotations

import numpy as np
import pytest

from cosim import Connection, Execution, PythonBlock, SlaveError, System
from cosim.slaves.python_block import BlockSlave
from cosim.slaves.factory import open_fmu

from .conftest import two_masses_exact

MS = 1_000_000
TIGHT = {"method": "DOP853", "rtol": 1e-11, "atol": 1e-13}


def split(fmu_dir, interface, h_ms, mass1="Mass1", stop_ms=2000, out_ms=80):
    kw = {"solver": TIGHT} if interface == "me" else {}
    a = open_fmu("a", fmu_dir[mass1], interface, **kw)
    b = open_fmu("b", fmu_dir["Mass2Coupling"], interface, **kw)
    conns = [Connection("a.x1", "b.x1"), Connection("a.v1", "b.v1"), Connection("b.F", "a.F")]
    # our compiler writes no output dependencies, so FMI says "depends on every input":
    # declare that Mass1's outputs (its states) do not depend on F within a step
    sysm = System([a, b], conns, h_ms * MS, feedthrough={"a": False})
    return Execution(sysm, 0, stop_ms * MS, output_interval_ns=out_ms * MS, outputs=["a.x1", "b.F"]).run()


@pytest.fixture(scope="module")
def monolithic(fmu_dir):
    s = open_fmu("m", fmu_dir["TwoMasses"], "me", solver=TIGHT)
    return Execution(System([s], [], 16 * MS), 0, 2000 * MS, output_interval_ns=80 * MS, outputs=["m.x1", "m.F"]).run()


def test_monolithic_fmu_matches_analytic(monolithic, fmu_dir):
    exact = two_masses_exact(monolithic.time)
    np.testing.assert_allclose(monolithic["m.x1"], exact[0], atol=1e-9)
    # CS with its internal solver at the default 10 ms step, within 1e-6 of the exact solution
    cs = Execution(System([open_fmu("m", fmu_dir["TwoMasses"], "cs")], [], 10 * MS), 0, 2000 * MS, outputs=["m.x1"]).run()
    np.testing.assert_allclose(cs["m.x1"], two_masses_exact(cs.time)[0], atol=1e-6)


@pytest.mark.parametrize("interface, order", [("cs", 1.0), ("me", 2.0)])
def test_split_converges_to_monolithic_with_predicted_order(fmu_dir, monolithic, interface, order):
    # CS holds inputs over a step: first order. ME interpolates x1, v1 (source stepped first)
    # and extrapolates F linearly (source steps after): second order.
    steps = [16, 8, 4]
    errs = []
    for h in steps:
        r = split(fmu_dir, interface, h)
        assert np.array_equal(r.time_ns, monolithic.time_ns)
        errs.append(np.max(np.abs(r["a.x1"] - monolithic["m.x1"])))
    rates = np.log2(np.array(errs[:-1]) / np.array(errs[1:]))
    assert np.all(np.abs(rates - order) < 0.15), (errs, rates)
    assert errs[-1] < (3e-3 if interface == "cs" else 5e-5)


def test_me_and_cs_of_one_fmu_agree(fmu_dir):
    runs = {}
    for iface in ("cs", "me"):
        s = open_fmu("m", fmu_dir["TwoMasses"], iface, **({"solver": {"rtol": 1e-9, "atol": 1e-12}} if iface == "me" else {}))
        runs[iface] = Execution(System([s], [], 5 * MS), 0, 2000 * MS, outputs=["m.x1", "m.x2", "m.F"]).run()
    for n in ("m.x1", "m.x2", "m.F"):
        scale = np.max(np.abs(runs["me"][n]))
        np.testing.assert_allclose(runs["cs"][n], runs["me"][n], atol=1e-6 * scale, rtol=0)
    assert runs["cs"].meta[0]["unit"] == "m"


@pytest.mark.parametrize("interface", ["cs", "me"])
def test_fmi3_slave_gives_the_fmi2_result(fmu_dir, interface):
    r2 = split(fmu_dir, interface, 8, "Mass1", stop_ms=400)
    r3 = split(fmu_dir, interface, 8, "Mass13", stop_ms=400)
    np.testing.assert_allclose(r3["a.x1"], r2["a.x1"], rtol=0, atol=1e-12)


def test_fmu_error_mid_run_stops_with_its_message_and_keeps_results(fmu_dir, tmp_path):
    s = open_fmu("f", fmu_dir["Failing"], "cs")
    with pytest.raises(SlaveError) as e:
        Execution(System([s], [], 10 * MS), 0, 2000 * MS, outputs=["f.y"]).run()
    err = e.value
    assert err.slave == "f" and err.function == "fmi2DoStep"
    assert err.time == pytest.approx(0.5)  # the root of y*y = 0.5 - t disappears at t = 0.5
    assert "did not converge" in err.fmu_message and "t = 0.5 s" in str(err)
    res = err.result
    assert res.status == "failed" and res.time[-1] == pytest.approx(0.5)
    np.testing.assert_allclose(res["f.y"][:-1], np.sqrt(0.5 - res.time[:-1]), atol=1e-6)
    res.to_csv(tmp_path / "partial.csv")
    assert (tmp_path / "partial.csv").read_text().count("\n") == len(res) + 1


def test_dopri5_in_the_compiled_loop_converges_with_order_2_and_matches_analytic(fmu_dir, monolithic):
    # Dormand-Prince in C with the same input interpolation as the Python ME path
    dp = {"method": "DOPRI5", "rtol": 1e-11, "atol": 1e-13}
    errs = []
    for h in (16, 8, 4):
        a = open_fmu("a", fmu_dir["Mass1"], "me", solver=dp)
        b = open_fmu("b", fmu_dir["Mass2Coupling"], "me", solver=dp)
        conns = [Connection("a.x1", "b.x1"), Connection("a.v1", "b.v1"), Connection("b.F", "a.F")]
        r = Execution(System([a, b], conns, h * MS, feedthrough={"a": False}), 0, 2000 * MS,
                      output_interval_ns=80 * MS, outputs=["a.x1"]).run()
        errs.append(np.max(np.abs(r["a.x1"] - monolithic["m.x1"])))
    rates = np.log2(np.array(errs[:-1]) / np.array(errs[1:]))
    assert np.all(np.abs(rates - 2.0) < 0.15), (errs, rates)
    s = open_fmu("m", fmu_dir["TwoMasses"], "me", solver=dp)
    mono = Execution(System([s], [], 16 * MS), 0, 2000 * MS, output_interval_ns=80 * MS, outputs=["m.x1"]).run()
    np.testing.assert_allclose(mono["m.x1"], two_masses_exact(mono.time)[0], atol=1e-9)


def test_dopri5_without_the_compiled_loop_is_refused_with_the_alternative(cfmus, monkeypatch):
    from cosim import ScenarioError

    monkeypatch.setenv("COSIM_NATIVE", "0")
    with pytest.raises(ScenarioError, match="DOPRI5 runs in the compiled inner loop.*use CVode"):
        open_fmu("b", cfmus["BouncingBall"], "me", solver={"method": "DOPRI5"})


class HeldForce(PythonBlock):
    """F = 5 sin(2 pi t), sampled at each step's start and held (a zero-order hold)."""

    outputs = {"F": 0.0}
    direct_feedthrough = False

    def step(self, t, dt):
        self["F"] = 5.0 * np.sin(2 * np.pi * t)


def test_cvode_restarts_where_a_held_input_jumps_and_matches_the_exact_discretisation(fmu_dir):
    import scipy.linalg

    h, n = 1e-3, 500
    mass = open_fmu("m", fmu_dir["Mass1"], "me", solver={"method": "CVode", "rtol": 1e-9, "atol": 1e-12})
    sysm = System([BlockSlave("f", HeldForce()), mass], [Connection("f.F", "m.F")], MS, feedthrough={"m": False})
    r = Execution(sysm, 0, n * MS, outputs=["m.x1", "m.v1"]).run()
    # exact: x_{k+1} = Ad x_k + Bd F_k with the ZOH matrices of m1 x'' = -k1 x - d1 x' + F
    a = np.array([[0.0, 1.0, 0.0], [-10.0, -0.2, 1.0], [0.0, 0.0, 0.0]])   # states x, v and the held F
    ad = scipy.linalg.expm(a * h)
    x, exact = np.array([0.1, 0.0, 0.0]), [np.array([0.1, 0.0])]
    for k in range(n):
        x[2] = 5.0 * np.sin(2 * np.pi * k * h)
        x = ad @ x
        exact.append(x[:2].copy())
    exact = np.array(exact)
    # CVode's global error at rtol 1e-9 over 499 restarts: 5e-8 in x, 5e-7 in v (measured); F held one
    # step late or early would be off by ~1e-5
    np.testing.assert_allclose(r["m.x1"], exact[:, 0], rtol=0, atol=2e-7)
    np.testing.assert_allclose(r["m.v1"], exact[:, 1], rtol=0, atol=2e-6)
    stats = r.statistics.per_slave["m"]
    assert stats["input_jumps"] == n - 1 and stats["restarts"] == 0   # F(0) = 0 equals its start value
    assert mass.function_evaluations / n < 28   # 22.7 measured; 32 when CVode stepped over the jumps
