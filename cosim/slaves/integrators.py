"""Integrators for Model Exchange slaves, and the event locator they share.

Both integrate ``dx/dt = f(t, x)`` given as two callbacks from the slave: ``rhs(t, x, dx)``
(fills ``dx``) and ``indicators(t, x, z)`` (fills the event indicators ``z``), where ``x``,
``dx`` and ``z`` are raw ``double*`` addresses (ints) that the slave hands straight to the
FMU. Their interface:

``reset(t, x)``
    start (again) at ``t`` from ``x``: at the start and after every event;
``advance(t_stop) -> (t, x, stopped)``
    integrate to ``t_stop`` or to the first state event before it, whichever comes first;
``on_step(t, x) -> bool`` (attribute, optional)
    called after every accepted integrator step with the state there (a step cut short by a
    state event ends at the event); returning True stops :meth:`advance` at that step.
    ``stopped`` is True when a state event or ``on_step`` ended the call early.

:class:`CVodeIntegrator` keeps its state (BDF order, step size, Jacobian) across calls, so a
smooth communication step costs a few right-hand sides; it uses the SUNDIALS libraries fmpy
bundles and their root finding on the indicators (as ``fmpy.simulate_fmu`` does; a root it
reports is refined with :func:`locate_event` on its interpolant, for indicators that reach zero
without a sign change), with Python callbacks or the C ones of :mod:`cosim.native`. :class:`ScipyIntegrator`
restarts a scipy ``OdeSolver`` at every call (keeping the last step size) and locates events
with :func:`locate_event`.

An event is a change of the FMI relation ``z > 0`` between two points (FMI 3, 3.1.6): an
indicator that touches zero from above is an event, one that leaves zero upward is too.
"""

from __future__ import annotations

import ctypes
from collections.abc import Callable

import numpy as np

__all__ = ["CVodeIntegrator", "ScipyIntegrator", "locate_event", "SCIPY_METHODS", "IntegratorError"]

SCIPY_METHODS = ("LSODA", "RK45", "RK23", "DOP853", "Radau", "BDF")


class IntegratorError(RuntimeError):
    """The integrator failed (step size too small, too many steps, an error in a callback)."""


Rhs = Callable[[float, int, int], None]


def locate_event(z_of: Callable[[float], np.ndarray], t_a: float, t_b: float, z_a: np.ndarray,
                 tol: float | None = None) -> float:
    """Earliest time in ``(t_a, t_b]`` where an indicator's ``z > 0`` differs from ``z_a``.

    Bisection on "some indicator has changed side since ``t_a``", assuming it has at ``t_b``
    (where the caller saw the change). It cannot fail: a sign change that the interpolant does
    not reproduce when refined converges to ``t_b``, an indicator touching zero counts as
    changed, several indicators changing in one step give the first of them.

    Parameters
    ----------
    z_of : callable
        ``z_of(t)``: indicators at ``t`` (on the integrator's interpolant).
    t_a, t_b : float
        The step; ``z_a`` are the indicators at ``t_a``.
    tol : float, optional
        Width of the final bracket (default ``1e-12 * max(1, |t_b|)``).

    Returns
    -------
    float
        The right end of the final bracket: the indicators there are on the new side.
    """
    pos_a = z_a > 0
    lo, hi = t_a, t_b
    tol = tol if tol is not None else 1e-12 * max(1.0, abs(t_b))
    for _ in range(200):
        if hi - lo <= tol:
            break
        mid = 0.5 * (lo + hi)
        if mid <= lo or mid >= hi:
            break
        if np.any((z_of(mid) > 0) != pos_a):
            hi = mid
        else:
            lo = mid
    return hi


class ScipyIntegrator:
    """A scipy ``OdeSolver`` restarted at every :meth:`advance` (``first_step`` carried over).

    Parameters
    ----------
    method : str
        One of :data:`SCIPY_METHODS`.
    rhs, indicators : callable
        See the module docstring.
    nx, nz : int
        Number of states and event indicators.
    rtol, atol, max_step : float
    """

    def __init__(self, method: str, rhs: Rhs, indicators: Rhs, nx: int, nz: int, *, rtol: float, atol: float,
                 max_step: float = np.inf) -> None:
        from scipy import integrate

        self._cls = getattr(integrate, method)
        self.method = method
        self._rhs, self._ind = rhs, indicators
        self.nx, self.nz = nx, nz
        self.rtol, self.atol, self.max_step = rtol, atol, max_step
        self._first_step: float | None = None
        self._z = np.zeros(nz)
        self.on_step: Callable[[float, np.ndarray], bool] | None = None

    def _f(self, t: float, x: np.ndarray) -> np.ndarray:
        x = np.ascontiguousarray(x, dtype=float)
        dx = np.empty(self.nx)
        self._rhs(t, x.ctypes.data, dx.ctypes.data)
        return dx

    def _z_at(self, t: float, x: np.ndarray) -> np.ndarray:
        x = np.ascontiguousarray(x, dtype=float)
        z = np.empty(self.nz)
        self._ind(t, x.ctypes.data, z.ctypes.data)
        return z

    def reset(self, t: float, x: np.ndarray) -> None:
        self.t, self.x = t, np.array(x, dtype=float)
        if self.nz:
            self._z = self._z_at(t, self.x)

    def advance(self, t_stop: float) -> tuple[float, np.ndarray, bool]:
        if t_stop <= self.t:
            return self.t, self.x, False
        first = min(self._first_step, t_stop - self.t) if self._first_step else None
        solver = self._cls(self._f, self.t, self.x, t_stop, rtol=self.rtol, atol=self.atol, max_step=self.max_step,
                           first_step=first)
        steps = []
        while solver.status == "running":
            message = solver.step()
            if solver.status == "failed":
                raise IntegratorError(f"{self.method} failed at t = {solver.t:.9g}: {message}")
            steps.append(solver.t - solver.t_old)
            if self.nz:
                z = self._z_at(solver.t, solver.y)
                if np.any((z > 0) != (self._z > 0)):
                    dense = solver.dense_output()
                    te = locate_event(lambda t: self._z_at(t, dense(t)), solver.t_old, solver.t, self._z)
                    xe = dense(te) if te < solver.t else solver.y
                    self._remember(steps)
                    self.t, self.x = te, np.array(xe, dtype=float)
                    self._z = self._z_at(te, self.x)
                    if self.on_step is not None:
                        self.on_step(self.t, self.x)
                    return self.t, self.x, True
                self._z = z
            if self.on_step is not None and self.on_step(solver.t, solver.y):
                self._remember(steps)
                self.t, self.x = float(solver.t), np.array(solver.y, dtype=float)
                return self.t, self.x, True
        self._remember(steps)
        self.t, self.x = float(solver.t), np.array(solver.y, dtype=float)
        return self.t, self.x, False

    def _remember(self, steps: list[float]) -> None:
        # the last step is cut at t_stop; the one before is the solver's own choice
        if len(steps) > 1:
            self._first_step = float(max(steps[-2:]))
        elif steps and self._first_step is None:
            self._first_step = float(steps[0])


class CVodeIntegrator:
    """CVode (BDF, dense Newton, root finding on the indicators) that persists across steps.

    The SUNDIALS libraries are those fmpy bundles (``fmpy.sundials``). Vectors are handed to the
    callbacks as raw addresses, so a right-hand side costs the FMU calls and one Python frame.

    Parameters
    ----------
    rhs, indicators : callable
        See the module docstring.
    nx, nz : int
    t0 : float
    x0 : ndarray
    rtol, atol, max_step : float
    max_steps : int
        Internal steps allowed per :meth:`advance`.
    native : tuple of int, optional
        ``(rhs, roots, user_data)``: C functions of the compiled inner loop (``kernel_rhs``,
        ``kernel_roots``) and their entry, used instead of ``rhs`` and ``indicators`` so that no
        right-hand side passes through Python.
    """

    def __init__(self, rhs, indicators, nx: int, nz: int, t0: float, x0: np.ndarray, *, rtol: float, atol: float,
                 max_step: float = np.inf, max_steps: int = 100000, native: tuple[int, int, int] | None = None) -> None:
        from fmpy.sundials import libraries as L
        from fmpy.sundials.cvode import CV_BDF

        self.nx, self.nz = nx, nz
        self._rhs_cb, self._ind_cb = rhs, indicators
        vp, ci, cd, sz = ctypes.c_void_p, ctypes.c_int, ctypes.c_double, ctypes.c_int64

        def bind(lib, name, res, *args):
            return ctypes.CFUNCTYPE(res, *args)((name, lib))

        cv, core = L.sundials_cvode, L.sundials_core
        self._CVode = bind(cv, "CVode", ci, vp, cd, vp, vp, ci)
        self._ReInit = bind(cv, "CVodeReInit", ci, vp, cd, vp)
        self._SetStopTime = bind(cv, "CVodeSetStopTime", ci, vp, cd)
        self._free_mem = bind(cv, "CVodeFree", None, vp)
        self._free_vec = bind(core, "N_VDestroy", None, vp)
        self._free_mat = bind(core, "SUNMatDestroy", None, vp)
        self._free_ls = bind(core, "SUNLinSolFree", ci, vp)
        self._free_ctx = bind(core, "SUNContext_Free", ci, vp)
        rhs_t = ctypes.CFUNCTYPE(ci, cd, vp, vp, vp)
        root_t = ctypes.CFUNCTYPE(ci, cd, vp, vp, vp)
        err_t = ctypes.CFUNCTYPE(None, ci, ctypes.c_char_p, ctypes.c_char_p, ctypes.c_char_p, ci, vp, vp)
        self._data: dict[int, int] = {}
        self._failure: BaseException | None = None
        self.error = ""
        self._f = rhs_t(self._rhs)
        self._g = root_t(self._roots)
        self._eh = err_t(self._on_error)

        self._ctx = vp()
        self._check(bind(core, "SUNContext_Create", ci, vp, vp)(None, ctypes.byref(self._ctx)), "SUNContext_Create")
        n = max(nx, 1)  # CVode needs a state; a model without one integrates a dummy 0
        self._y = bind(L.sundials_nvecserial, "N_VNew_Serial", vp, sz, vp)(n, self._ctx)
        self._atol_v = bind(L.sundials_nvecserial, "N_VNew_Serial", vp, sz, vp)(n, self._ctx)
        self._yp = self._data_ptr(self._y)
        self.x = np.ctypeslib.as_array((ctypes.c_double * n).from_address(self._yp))
        np.ctypeslib.as_array((ctypes.c_double * n).from_address(self._data_ptr(self._atol_v)))[:] = atol
        self.x[:nx] = x0
        self._mem = bind(cv, "CVodeCreate", vp, ci, vp)(CV_BDF, self._ctx)
        if native is not None:
            f, g, user = native
            self._check(bind(cv, "CVodeInit", ci, vp, vp, cd, vp)(self._mem, f, t0, self._y), "CVodeInit")
            self._check(bind(cv, "CVodeSetUserData", ci, vp, vp)(self._mem, user), "CVodeSetUserData")
        else:
            f, g = self._f, self._g
            self._check(bind(cv, "CVodeInit", ci, vp, rhs_t, cd, vp)(self._mem, f, t0, self._y), "CVodeInit")
        self._check(bind(cv, "CVodeSVtolerances", ci, vp, cd, vp)(self._mem, rtol, self._atol_v), "CVodeSVtolerances")
        if nz:
            root = bind(cv, "CVodeRootInit", ci, vp, ci, vp if native is not None else root_t)
            self._check(root(self._mem, nz, g), "CVodeRootInit")
            self._check(bind(cv, "CVodeSetNoInactiveRootWarn", ci, vp)(self._mem), "CVodeSetNoInactiveRootWarn")
        self._A = bind(L.sundials_sunmatrixdense, "SUNDenseMatrix", vp, sz, sz, vp)(n, n, self._ctx)
        self._LS = bind(L.sundials_sunlinsoldense, "SUNLinSol_Dense", vp, vp, vp, vp)(self._y, self._A, self._ctx)
        self._check(bind(cv, "CVodeSetLinearSolver", ci, vp, vp, vp)(self._mem, self._LS, self._A), "CVodeSetLinearSolver")
        if np.isfinite(max_step):
            self._check(bind(cv, "CVodeSetMaxStep", ci, vp, cd)(self._mem, max_step), "CVodeSetMaxStep")
        self._check(bind(cv, "CVodeSetMaxNumSteps", ci, vp, ctypes.c_long)(self._mem, max_steps), "CVodeSetMaxNumSteps")
        self._check(bind(core, "SUNContext_PushErrHandler", ci, vp, err_t, vp)(self._ctx, self._eh, None),
                    "SUNContext_PushErrHandler")
        self._tret = ctypes.c_double()
        self._tret_ref = ctypes.byref(self._tret)
        self._GetDky = bind(cv, "CVodeGetDky", ci, vp, cd, ci, vp)
        self._GetLastStep = bind(cv, "CVodeGetLastStep", ci, vp, vp)
        self._GetCurrentTime = bind(cv, "CVodeGetCurrentTime", ci, vp, vp)
        self._dky = bind(L.sundials_nvecserial, "N_VNew_Serial", vp, sz, vp)(n, self._ctx)
        self._dky_x = np.ctypeslib.as_array((ctypes.c_double * n).from_address(self._data_ptr(self._dky)))
        self._z = np.zeros(max(nz, 1))
        self.t = self._t_reset = t0
        self.on_step: Callable[[float, np.ndarray], bool] | None = None

    # --- callbacks (called from C: exceptions must not escape) ------------------------------
    def _data_ptr(self, vec: int) -> int:
        p = self._data.get(vec)
        if p is None:  # N_Vector -> content -> data (length int64, own_data int, data pointer)
            content = ctypes.c_void_p.from_address(vec).value
            p = self._data[vec] = ctypes.c_void_p.from_address(content + 16).value
        return p

    def _rhs(self, t, y, ydot, user_data) -> int:
        try:
            if self.nx:
                self._rhs_cb(t, self._data_ptr(y), self._data_ptr(ydot))
            else:
                ctypes.c_double.from_address(self._data_ptr(ydot)).value = 0.0
            return 0
        except BaseException as exc:  # reported by advance() after CVode returns
            self._failure = exc
            return -1

    def _roots(self, t, y, gout, user_data) -> int:
        try:
            self._ind_cb(t, self._data_ptr(y), gout)
            return 0
        except BaseException as exc:
            self._failure = exc
            return -1

    def _on_error(self, line, func, file, msg, code, user_data, ctx) -> None:
        self.error = f"{(func or b'').decode()}: {(msg or b'').decode()}"

    def _check(self, flag: int, what: str) -> None:
        if flag < 0:
            raise IntegratorError(f"{what} failed (flag {flag}){': ' + self.error if self.error else ''}")

    # --- interface --------------------------------------------------------------------------
    def reset(self, t: float, x: np.ndarray) -> None:
        self.x[: self.nx] = x
        self._check(self._ReInit(self._mem, t, self._y), "CVodeReInit")
        self.t = self._t_reset = t

    def advance(self, t_stop: float) -> tuple[float, np.ndarray, bool]:
        if t_stop <= self.t:
            return self.t, self.x[: self.nx], False
        self._check(self._SetStopTime(self._mem, t_stop), "CVodeSetStopTime")
        if self.on_step is None:
            flag = self._call_cvode(t_stop, 1)  # CV_NORMAL, stops at t_stop
            if flag == 2:  # CV_ROOT_RETURN
                self._refine_root()
            return self.t, self.x[: self.nx], flag == 2
        while True:  # CV_ONE_STEP: back after every internal step, for on_step
            flag = self._call_cvode(t_stop, 2)
            if flag == 2:
                self._refine_root()
            stop = self.on_step(self.t, self.x[: self.nx])
            if flag == 2 or stop:
                return self.t, self.x[: self.nx], True
            if flag == 1 or self.t >= t_stop:  # CV_TSTOP_RETURN
                return self.t, self.x[: self.nx], False

    def _refine_root(self) -> None:
        """Move a root CVode reports to the first time in its last step where ``z > 0`` changes.

        CVode locates sign changes precisely, but an indicator that reaches zero and stays there
        changes the relation without a sign change: CVode reports it at the end of the step that
        ended on the zero. :func:`locate_event` on CVode's interpolant (``CVodeGetDky``) finds the
        time the relation changed; for a sign change it returns CVode's own root (within 1e-12).
        """
        h, t_cur = ctypes.c_double(), ctypes.c_double()
        self._check(self._GetLastStep(self._mem, ctypes.byref(h)), "CVodeGetLastStep")
        self._check(self._GetCurrentTime(self._mem, ctypes.byref(t_cur)), "CVodeGetCurrentTime")
        t_root = self.t
        t_lo = max(self._t_reset, t_cur.value - abs(h.value))   # the interpolant's interval
        if t_lo >= t_root:
            return
        z_lo = self._z_dense(t_lo)
        changed = np.flatnonzero((z_lo > 0) != (self._z_dense(t_root) > 0))   # the others did not cause this root
        if not len(changed):
            return
        te = locate_event(lambda t: self._z_dense(t)[changed], t_lo, t_root, z_lo[changed])
        if te < t_root - 1e-12 * max(1.0, abs(t_root)):
            self._z_dense(te)  # leaves the interpolated state in _dky
            self.x[: self.nx] = self._dky_x[: self.nx]
            self.t = self._tret.value = te

    def _z_dense(self, t: float) -> np.ndarray:
        """Indicators at ``t`` on CVode's interpolant of its last step."""
        self._check(self._GetDky(self._mem, t, 0, self._dky), "CVodeGetDky")
        self._ind_cb(t, self._dky_x.ctypes.data, self._z.ctypes.data)
        return self._z[: self.nz].copy()

    def _call_cvode(self, t_stop: float, task: int) -> int:
        flag = self._CVode(self._mem, t_stop, self._y, self._tret_ref, task)
        if self._failure is not None:
            exc, self._failure = self._failure, None
            raise exc
        if flag < 0:
            raise IntegratorError(f"CVode failed at t = {self._tret.value:.9g} (flag {flag}): {self.error}")
        self.t = self._tret.value
        return flag

    def close(self) -> None:
        """Free the SUNDIALS memory (safe to call twice)."""
        if getattr(self, "_mem", None):
            self._free_mem(ctypes.byref(ctypes.c_void_p(self._mem)))
            self._free_ls(self._LS)
            self._free_mat(self._A)
            self._free_vec(self._y)
            self._free_vec(self._atol_v)
            self._free_vec(self._dky)
            self._free_ctx(ctypes.byref(self._ctx))
            self._mem = None

    def __del__(self) -> None:
        self.close()
