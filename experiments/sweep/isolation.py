"""Run each sweep point in a child process of the dask worker, so a crash or a hang costs one run.

An FMU that segfaults or calls ``abort()`` would take the dask worker down with it, and dask
would then re-run every task that was on that worker (``allowed-failures``) — the innocent ones
included. A C function that never returns cannot be interrupted from a Python thread either.
So every worker thread keeps one long-lived child interpreter (started once, imports done once)
and sends it one run at a time over a pipe: a child that dies is reported as :class:`RunDied`
with its signal, one that exceeds the time limit is killed and reported as :class:`RunTimeout`,
and the next run starts a fresh child.

The child is a plain ``subprocess`` (not ``multiprocessing``): dask's worker processes are
daemonic, and daemonic processes may not have multiprocessing children.
"""

from __future__ import annotations

import logging
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import threading
import time
from multiprocessing.connection import Connection
from typing import Any

__all__ = ["IsolatedRunner", "RunDied", "RunTimeout", "runner"]

log = logging.getLogger(__name__)

#: Seconds a new child may take to import the toolchain before it counts as broken.
STARTUP_LIMIT = 300.0


class RunDied(RuntimeError):
    """The child process running a point died (signal or exit status in the message)."""


class RunTimeout(RuntimeError):
    """A point ran longer than its time limit; its child process was killed."""


def _describe(returncode: int | None) -> str:
    if returncode is None:
        return "still running"
    if returncode < 0:
        try:
            return f"killed by {signal.Signals(-returncode).name}"
        except ValueError:
            return f"killed by signal {-returncode}"
    return f"exited with status {returncode}"


class IsolatedRunner:
    """One child interpreter that runs :func:`experiments.sweep.execute.run_point` on request."""

    def __init__(self) -> None:
        self.proc: subprocess.Popen | None = None
        self._tmp: str | None = None
        self._send: Connection | None = None
        self._recv: Connection | None = None

    def _start(self) -> None:
        to_child_r, to_child_w = os.pipe()
        from_child_r, from_child_w = os.pipe()
        code = f"from experiments.sweep.isolation import serve; serve({to_child_r}, {from_child_w})"
        # its own temporary folder (FMUs are unpacked there), removed with it even if it was killed mid-run
        self._tmp = tempfile.mkdtemp(prefix="gyrocosim-run-")
        self.proc = subprocess.Popen([sys.executable, "-c", code], pass_fds=(to_child_r, from_child_w),
                                     stdin=subprocess.DEVNULL, env={**os.environ, "TMPDIR": self._tmp})
        os.close(to_child_r)
        os.close(from_child_w)
        self._send = Connection(to_child_w, readable=False)
        self._recv = Connection(from_child_r, writable=False)
        # The parent's import path (a test's rootdir, a study's folder) goes first, like multiprocessing's.
        self._send.send(list(sys.path))
        if not self._recv.poll(STARTUP_LIMIT):
            self._kill()
            raise RunDied(f"the run process did not start within {STARTUP_LIMIT:g} s")
        try:
            self._recv.recv()
        except EOFError:
            raise RunDied(f"the run process died while starting: {self._reap()}") from None

    def _reap(self) -> str:
        proc, self.proc = self.proc, None
        for conn in (self._send, self._recv):
            if conn is not None:
                conn.close()
        self._send = self._recv = None
        what = _describe(proc.wait()) if proc is not None else "was not running"
        if self._tmp:
            shutil.rmtree(self._tmp, ignore_errors=True)
        return what

    def _kill(self) -> None:
        if self.proc is not None:
            self.proc.kill()
            self._reap()

    def start(self) -> None:
        """Start the child unless it is running (a run's time then excludes the start-up)."""
        if self.proc is None or self.proc.poll() is not None:
            if self.proc is not None:
                self._reap()
            self._start()

    def call(self, job: dict[str, Any], timeout: float | None = None) -> dict[str, Any]:
        """Run one job in the child and return its outcome.

        Raises
        ------
        RunDied
            When the child died during the run (an FMU crash, ``os.abort()``).
        RunTimeout
            When the run took longer than ``timeout`` seconds; the child is killed.
        """
        self.start()
        try:
            self._send.send(job)
        except (BrokenPipeError, OSError):
            raise RunDied(f"the run process died before the run was sent: {self._reap()}") from None
        if not self._recv.poll(timeout):
            self._kill()
            raise RunTimeout(f"run exceeded the time limit of {timeout:g} s; its process was killed")
        try:
            out = self._recv.recv()
        except EOFError:
            raise RunDied(f"the run process died during the run: {self._reap()}") from None
        return out


_local = threading.local()


def runner() -> IsolatedRunner:
    """The runner of the calling thread (one child per worker thread)."""
    r = getattr(_local, "runner", None)
    if r is None:
        r = _local.runner = IsolatedRunner()
    return r


def _exit_with(parent: int) -> None:
    """Exit as soon as the parent is gone (a killed dask worker must not leave a hung run behind)."""
    while os.getppid() == parent:
        time.sleep(1.0)
    _remove_own_tmp()
    os._exit(3)


def _remove_own_tmp() -> None:
    """Remove the temporary folder the parent made for this process (it does not outlive its runner)."""
    tmp = tempfile.gettempdir()
    if os.path.basename(tmp).startswith("gyrocosim-run-"):
        shutil.rmtree(tmp, ignore_errors=True)


def serve(fd_in: int, fd_out: int) -> None:
    """Child side: read jobs, run them, send the outcomes; exit when the parent closes the pipe or dies."""
    threading.Thread(target=_exit_with, args=(os.getppid(),), daemon=True).start()
    recv, send = Connection(fd_in, writable=False), Connection(fd_out, readable=False)
    sys.path[:0] = [p for p in recv.recv() if p not in sys.path]
    from experiments.sweep.execute import run_point

    send.send("ready")
    while True:
        try:
            job = recv.recv()
        except EOFError:
            _remove_own_tmp()
            return
        send.send(run_point(job))
