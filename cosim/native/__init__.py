"""The compiled inner loop (``kernel.c``): FMUs, noise sources and compiled blocks stepped in C.

Built with gcc on first use into the user's cache (``$XDG_CACHE_HOME/gyrocosim``, else
``~/.cache/gyrocosim``), keyed by the source's hash, and loaded with ctypes; so are the
compiled steps of blocks (:func:`load_step`, for :class:`cosim.block.CStep`). Without gcc, or
with ``COSIM_NATIVE=0`` in the environment, :func:`load` returns None and the master runs
every slave in Python, with the same results bit for bit (the kernel does the same IEEE
operations in the same order; it is compiled with ``-ffp-contract=off``).
"""

from __future__ import annotations

import ctypes
import hashlib
import logging
import os
import shutil
import subprocess
import tempfile
from pathlib import Path

__all__ = ["load", "load_step", "Entry", "K_FMU2", "K_FMU3", "K_NOISE", "K_ME2", "K_ME3", "K_BLOCK",
           "AT_SET", "AT_STEP", "AT_GET", "AT_REFILL", "AT_EVENT", "AT_SET_DER", "EV_STATE", "EV_TIME", "EV_STEP", "EV_TERMINATE"]

log = logging.getLogger(__name__)

SOURCE = Path(__file__).with_name("kernel.c")
K_FMU2, K_FMU3, K_NOISE, K_ME2, K_ME3, K_BLOCK = 0, 1, 2, 3, 4, 5
HOLD, INTERPOLATE, EXTRAPOLATE, SLOPE, HERMITE = 0, 1, 2, 3, 4
AT_SET, AT_STEP, AT_GET, AT_REFILL, AT_EVENT, AT_SET_DER = 1, 2, 3, 4, 5, 6
#: why a Model Exchange entry stopped at an event (``Entry.event``, bits)
EV_STATE, EV_TIME, EV_STEP, EV_TERMINATE = 1, 2, 4, 8

_vp, _i32, _i64, _d = ctypes.c_void_p, ctypes.c_int32, ctypes.c_int64, ctypes.c_double


class Entry(ctypes.Structure):
    """One slave in the kernel (the C struct ``Entry`` of kernel.c)."""

    _fields_ = [("kind", _i32), ("at", _i32), ("status", _i32), ("n_in", _i32), ("n_out", _i32), ("pad", _i32),
                ("c", _vp), ("set", _vp), ("get", _vp), ("step", _vp), ("vr_in", _vp), ("vr_out", _vp),
                ("src", _vp), ("gain", _vp), ("offset", _vp), ("input", _vp), ("out", _i64),
                ("z", _vp), ("rows", _i64), ("row", _i64), ("params", _vp),
                ("flags", ctypes.c_bool * 4), ("last", ctypes.c_double), ("busy_ns", _i64), ("steps", _i64),
                ("set_time", _vp), ("set_states", _vp), ("get_der", _vp), ("nx", _i32), ("pad2", _i32),
                ("x", _vp), ("work", _vp), ("mode", _vp), ("prev", _vp), ("a", _vp), ("b", _vp),
                ("h_next", _d), ("rtol", _d), ("atol", _d), ("dt_prev", _d), ("max_step", _d),
                ("rhs", _i64), ("rejected", _i64), ("t0", _d), ("get_ind", _vp), ("nz", _i32), ("pad3", _i32),
                ("ind", _vp), ("completed", _vp), ("t_event", _d), ("t_cur", _d),
                ("event", _i32), ("resume", _i32), ("fresh", _i32), ("pad4", _i32), ("accepted", _i64),
                ("n_der", _i32), ("pad5", _i32), ("set_der", _vp), ("vr_der", _vp), ("der_order", _vp),
                ("der_src", _vp), ("der_gain", _vp), ("der_offset", _vp), ("der_in", _vp),
                ("c2", _vp), ("c3", _vp), ("prev_rate", _vp), ("rate_from", _vp)]


_lib: ctypes.CDLL | None = None
_tried = False


def _cache_dir() -> Path:
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "gyrocosim"


def _build(source: Path, target: Path) -> None:
    target.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(suffix=".so", dir=target.parent)
    os.close(fd)
    try:
        subprocess.run(["gcc", "-O2", "-shared", "-fPIC", "-ffp-contract=off", "-std=c11", "-D_POSIX_C_SOURCE=199309L",
                        str(source), "-o", tmp, "-lm"], check=True, capture_output=True, text=True)
        os.replace(tmp, target)  # atomic: a concurrent run sees the whole library or none
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)


def _compiled(source: Path) -> ctypes.CDLL | None:
    """``source`` built (once per content) and loaded, or None with the reason logged."""
    digest = hashlib.sha256(source.read_bytes()).hexdigest()[:16]
    target = _cache_dir() / f"{source.stem}-{digest}.so"
    try:
        if not target.is_file():
            if shutil.which("gcc") is None:
                log.info("gcc not found: %s is not compiled, its slaves step in Python", source.name)
                return None
            _build(source, target)
        return ctypes.CDLL(str(target))
    except (OSError, subprocess.CalledProcessError) as exc:
        detail = getattr(exc, "stderr", "") or exc
        log.warning("%s cannot be compiled (%s); its slaves step in Python", source.name, detail)
        return None


def load() -> ctypes.CDLL | None:
    """The kernel library, or None when disabled or not buildable (then the master runs in Python)."""
    global _lib, _tried
    if os.environ.get("COSIM_NATIVE", "1") == "0":
        return None
    if _tried:
        return _lib
    _tried = True
    lib = _compiled(SOURCE)
    if lib is None:
        return None
    # addresses travel as ints (cheaper to convert than typed pointers, once per base step)
    lib.kernel_step.argtypes = [_vp, _i32, _i32, _vp, ctypes.c_double, ctypes.c_double]
    lib.kernel_step.restype = _i32
    lib.kernel_steps.argtypes = [_vp, _i32, _vp, _i64, _i64, _i64, _vp]
    lib.kernel_steps.restype = _i64
    _lib = lib
    return lib


_steps: dict[tuple[Path, str], int | None] = {}


def load_step(source: Path, function: str) -> int | None:
    """Address of a block's compiled step ``function`` in the C file ``source``, or None.

    The function has the signature of ``block_fn`` in kernel.c::

        int function(double t, double dt, const double *u, double *y, double *s, const double *p);

    (inputs, outputs, state, parameters; 0 on success). None when the kernel is disabled or
    the file cannot be compiled: the block then steps in Python.
    """
    if load() is None:
        return None
    key = (Path(source).resolve(), function)
    if key not in _steps:
        lib = _compiled(key[0])
        fn = getattr(lib, function, None) if lib is not None else None
        _steps[key] = ctypes.cast(fn, ctypes.c_void_p).value if fn is not None else None
        if lib is not None and fn is None:
            log.warning("%s defines no function %s; the block steps in Python", source, function)
    return _steps[key]
