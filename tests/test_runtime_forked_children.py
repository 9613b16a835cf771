"""Children forked from the launcher (groundstation.processes.forked): exit codes, signals, logs, start-up."""

from __future__ import annotations

import os
import signal
import subprocess
import sys

import pytest
import torch

from groundstation.processes import forked
from groundstation.processes.forked import ForkedProcess, fork_available, run_gs
from groundstation.processes.launch import LaunchOptions, Launcher, check_spawn
from groundstation.errors import InputError
from groundstation.mission import load_mission

pytestmark = pytest.mark.skipif(not fork_available(), reason="forked children need os.fork and os.pidfd_open")


@pytest.fixture(autouse=True)
def one_torch_thread():
    """As the launcher runs (prepare_launcher): the test process's own thread count is put back afterwards."""
    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(threads)


def _blocked_child(tmp_path, read_fd: int) -> ForkedProcess:
    """A child that blocks until the test writes a byte to its pipe (then exits with that byte's value)."""
    return ForkedProcess(lambda: os.read(read_fd, 1)[0], tmp_path / "child.log", "blocked")


def test_exit_code_output_and_its_own_session(tmp_path):
    def child() -> int:
        print("hello from", os.getpid(), "session", os.getsid(0))
        print("to stderr", file=sys.stderr)
        return 3

    process = ForkedProcess(child, tmp_path / "child.log", "hello")
    assert process.wait(timeout=30) == 3 and process.returncode == 3 and process.poll() == 3
    log = (tmp_path / "child.log").read_text()
    assert f"hello from {process.pid} session {process.pid}" in log and "to stderr" in log


def test_wait_times_out_while_it_runs_and_kill_reads_as_a_signal(tmp_path):
    read_fd, write_fd = os.pipe()
    process = _blocked_child(tmp_path, read_fd)
    assert process.poll() is None
    with pytest.raises(subprocess.TimeoutExpired):
        process.wait(timeout=0.05)
    process.kill()
    assert process.wait(timeout=30) == -signal.SIGKILL
    process.kill()  # after reaping: nothing is signalled (the pid may be another process's by then)
    os.close(read_fd)
    os.close(write_fd)


def test_the_child_exits_with_what_its_target_returns_once_it_runs_on(tmp_path):
    read_fd, write_fd = os.pipe()
    process = _blocked_child(tmp_path, read_fd)
    os.write(write_fd, bytes([7]))
    assert process.wait(timeout=30) == 7
    os.close(read_fd)
    os.close(write_fd)


def test_an_exception_in_the_child_is_exit_code_1_with_its_traceback_in_the_log(tmp_path):
    def child() -> int:
        raise RuntimeError("the child failed")

    process = ForkedProcess(child, tmp_path / "child.log", "failing")
    assert process.wait(timeout=30) == 1
    log = (tmp_path / "child.log").read_text()
    assert "Traceback" in log and "RuntimeError: the child failed" in log


def test_a_gs_command_runs_in_the_child_as_on_its_command_line(tmp_path):
    good = ForkedProcess(lambda: run_gs(["validate", "mission_files/demo.yaml"]), tmp_path / "good.log", "good")
    bad = ForkedProcess(lambda: run_gs(["validate", "tests/data/no_such_mission.yaml"]), tmp_path / "bad.log", "bad")
    assert good.wait(timeout=60) == 0 and bad.wait(timeout=60) == 2
    assert "demo" in (tmp_path / "good.log").read_text()
    bad_log = (tmp_path / "bad.log").read_text()
    assert "no_such_mission.yaml" in bad_log and "Traceback" not in bad_log


def test_forking_from_a_process_with_a_torch_thread_pool_is_refused(tmp_path):
    torch.set_num_threads(2)
    with pytest.raises(RuntimeError, match="one thread"):
        ForkedProcess(lambda: 0, tmp_path / "child.log", "refused")


def test_the_launcher_forks_by_default_here_and_refuses_an_unknown_way_by_name():
    assert check_spawn("exec") == "exec" and check_spawn(None) == "fork" and check_spawn(None, "cuda:0") == "exec"
    with pytest.raises(InputError, match="--spawn: fork with --device cuda"):
        check_spawn("fork", "cuda")
    with pytest.raises(InputError, match="--spawn: expected fork or exec, found 'thread'"):
        check_spawn("thread")


def test_the_child_starts_with_what_the_parent_imported_and_its_own_name(tmp_path):
    sentinel = type(sys)("gs_test_imported_in_the_parent")
    sys.modules[sentinel.__name__] = sentinel
    try:
        def child() -> int:
            with open("/proc/self/comm") as comm:
                print("comm", comm.read().strip())
            return 0 if sys.modules.get(sentinel.__name__) is sentinel else 5

        process = ForkedProcess(child, tmp_path / "child.log", "w12")
    finally:
        del sys.modules[sentinel.__name__]
    assert process.wait(timeout=30) == 0
    assert "comm gs-w12" in (tmp_path / "child.log").read_text()


@pytest.mark.parametrize("spawn, kind", [("fork", ForkedProcess), ("exec", subprocess.Popen)])
def test_the_launcher_spawns_each_child_as_asked(tmp_path, spawn, kind):
    mission = "mission_files/demo.yaml"
    options = LaunchOptions(mission=mission, headless=True, log_dir=str(tmp_path), spawn=spawn)
    launcher = Launcher(load_mission(mission), options)
    launcher.plan_children()
    launcher.children = [c for c in launcher.children if c.name == "w1"]
    launcher.children[0].args = ["validate", mission]
    launcher.spawn()
    child = launcher.children[0].process
    assert isinstance(child, kind) and child.wait(timeout=60) == 0
    assert "demo" in (tmp_path / "w1.log").read_text()


def test_a_child_whose_launcher_died_before_it_was_armed_runs_nothing(tmp_path):
    """A child whose parent is not the launcher it was forked for any more (the launcher died before the child
    armed its parent-death signal) exits at once: nothing would ever stop it."""
    marker = tmp_path / "ran"
    with open(tmp_path / "child.log", "ab") as log:
        pid = os.fork()
        if pid == 0:
            forked._child(lambda: marker.write_text("ran") and 0, log.fileno(), "orphan", launcher=-1)
    assert os.waitstatus_to_exitcode(os.waitpid(pid, 0)[1]) == 1 and not marker.exists()


def test_the_launcher_leaves_what_its_imports_made_out_of_the_childrens_garbage_collections():
    code = ("import gc; from groundstation.processes.forked import prepare_launcher; before = gc.get_freeze_count(); "
            "prepare_launcher(); print(before, gc.get_freeze_count())")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120, check=True)
    before, frozen = map(int, out.stdout.split())
    assert before == 0 and frozen > 100_000

