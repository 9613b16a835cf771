"""Children of `gs launch` forked from the launcher once it has imported their code (`--spawn fork`).

A fresh interpreter per child imports torch, zenoh, filterpy and the planner again (2-3 s of CPU each):
the A-E-R-O demo starts 20 of them, which kept a 2-core machine busy for most of a minute before the
first takeoff. A forked child shares the imported modules with the launcher (copy-on-write) and goes
straight to its own work. It runs the same `gs` command line that `--spawn exec` would start as a new
interpreter, with its own session, stdin from /dev/null and stdout / stderr into its log.

Forking is safe here because nothing in the launcher that a child could inherit half-done is running:
the launcher forks before it opens its zenoh session or starts a thread, and it runs torch on one
thread (`prepare_launcher`), so that no OpenMP pool exists to be lost in the child (an OpenMP
parallel region in a child of a process that had one can hang). numpy's OpenBLAS pool is the one
thread there is; OpenBLAS stops it around fork and starts it again where needed.

`ForkedProcess` is the part of `subprocess.Popen` the launcher uses (pid, poll, wait, signals,
returncode), so that both ways of spawning look alike to it. Linux only (os.pidfd_open).
"""

from __future__ import annotations

import atexit
import ctypes
import gc
import importlib
import os
import select
import signal
import subprocess
import sys
import traceback
from collections.abc import Callable, Sequence
from pathlib import Path

# what a child of each kind runs, imported once in the launcher (the dashboard's rerun is left to its child)
CHILD_MODULES = {
    "sim": "groundstation.processes.sim",
    "radio": "groundstation.processes.radio",
    "tracker": "groundstation.processes.tracker",
    "sequencer": "groundstation.processes.sequencer",
    "worker": "groundstation.processes.worker",
}
_PR_SET_NAME = 15
_PR_SET_PDEATHSIG = 1


def fork_available() -> bool:
    """Whether this platform can fork children and wait for them with a timeout (Linux 5.3+)."""
    return hasattr(os, "fork") and hasattr(os, "pidfd_open")


def prepare_launcher() -> None:
    """Before the launcher loads the mission: torch on one thread (no OpenMP pool to fork), the modules its
    children run (CHILD_MODULES) imported, and what they made frozen out of the garbage collector."""
    import torch

    torch.set_num_threads(1)
    for module in CHILD_MODULES.values():
        importlib.import_module(module)
    # the ~200k objects of the imported modules live as long as the process: a child's full collection walked
    # them all (314 ms once in a wall-clock sequencer), and writing their collector fields un-shares the
    # children's copy-on-write pages (what the Python docs advise for fork without exec)
    gc.freeze()


def die_with_parent() -> None:
    """In a child: SIGTERM when the launcher dies (Linux); a no-op elsewhere."""
    try:
        ctypes.CDLL("libc.so.6", use_errno=True).prctl(_PR_SET_PDEATHSIG, signal.SIGTERM)
    except OSError:
        pass


def run_gs(args: Sequence[str]) -> int:
    """`gs ARGS` in this process, as its command line would: the exit code (bad input: a message and 2)."""
    from groundstation.cli.main import main

    sys.argv = ["gs", *args]
    try:
        main(list(args))
    except SystemExit as exc:
        if exc.code is None or isinstance(exc.code, int):
            return exc.code or 0
        print(exc.code, file=sys.stderr)
        return 1
    return 0


class ForkedProcess:
    """A child forked to run `target()` (its return value is the exit code), its output written to `log_path`.

    Like subprocess.Popen: `returncode` is None while it runs, then its exit code, or -N after signal N.
    """

    def __init__(self, target: Callable[[], int], log_path: Path, name: str) -> None:
        torch = sys.modules.get("torch")
        if torch is not None and torch.get_num_threads() != 1:
            # measured: a child of a process whose OpenMP pool had run hangs in its first torch op
            raise RuntimeError("fork children only from a process whose torch runs on one thread (prepare_launcher)")
        for stream in (sys.stdout, sys.stderr):  # or the child would write the launcher's buffered output again
            stream.flush()
        launcher = os.getpid()
        with open(log_path, "wb") as log:
            pid = os.fork()
            if pid == 0:
                _child(target, log.fileno(), name, launcher)  # never returns
        self.pid = pid
        self.returncode: int | None = None
        self._pidfd = os.pidfd_open(pid)

    def poll(self) -> int | None:
        if self.returncode is None:
            pid, status = os.waitpid(self.pid, os.WNOHANG)
            if pid:
                self._reaped(status)
        return self.returncode

    def wait(self, timeout: float | None = None) -> int:
        """The exit code, once the child has exited; subprocess.TimeoutExpired after `timeout` seconds."""
        if self.returncode is None:
            ready, _, _ = select.select([self._pidfd], [], [], timeout)
            if not ready:
                raise subprocess.TimeoutExpired(f"pid {self.pid}", timeout)
            self._reaped(os.waitpid(self.pid, 0)[1])
        return self.returncode

    def send_signal(self, sig: int) -> None:
        if self.poll() is None:  # not after reaping: the pid may belong to another process by then
            os.kill(self.pid, sig)

    def terminate(self) -> None:
        self.send_signal(signal.SIGTERM)

    def kill(self) -> None:
        self.send_signal(signal.SIGKILL)

    def _reaped(self, status: int) -> None:
        self.returncode = os.waitstatus_to_exitcode(status)
        os.close(self._pidfd)


def _child(target: Callable[[], int], log_fd: int, name: str, launcher: int) -> None:
    """The forked child: detach as `Popen(start_new_session=True)` would, run target, exit without ever returning
    into the launcher's code (its `finally` blocks and exit handlers are the launcher's, not the child's)."""
    code = 1
    try:
        atexit._clear()  # the launcher's exit handlers are not this process's
        os.setsid()  # a terminal's Ctrl-C reaches the launcher only, which lands the drones first
        die_with_parent()
        if os.getppid() != launcher:  # it died before the parent-death signal was armed: nobody would stop this one
            return
        ctypes.CDLL("libc.so.6").prctl(_PR_SET_NAME, f"gs-{name}"[:15].encode())  # its name in top and ps -L
        null = os.open(os.devnull, os.O_RDONLY)
        os.dup2(null, 0)
        os.dup2(log_fd, 1)
        os.dup2(log_fd, 2)
        os.close(null)
        signal.signal(signal.SIGINT, signal.default_int_handler)  # what a new interpreter starts with
        signal.signal(signal.SIGTERM, signal.SIG_DFL)
        # fresh line-buffered streams on the new descriptors (the launcher's may be a test runner's capture)
        sys.stdout = open(1, "w", buffering=1, closefd=False)  # noqa: SIM115 - they live as long as the process
        sys.stderr = open(2, "w", buffering=1, closefd=False)  # noqa: SIM115
        code = target()
    except BaseException:  # noqa: BLE001 - whatever happens, the child ends here with its traceback in its log
        traceback.print_exc()
    finally:
        try:
            atexit._run_exitfuncs()
            sys.stdout.flush()
            sys.stderr.flush()
        finally:
            os._exit(code)
