"""Running `gs launch` in end-to-end tests: real processes, real zenoh on loopback, lockstep clock.

    with Launched("tests/data/e2e/two_phase.yaml", tmp_path, "--workers-per-process", "3") as run:
        run.wait_for_phase("square")
        rc, output, summary = run.finish()

The test joins the launcher's hub with its own session (run.session) to watch the bus and to call the
operator commands in-process (run.gs("kill", "cf2")): the same code as `gs kill --connect ...`. The sim's
first tick waits for the test's token gs/alive/observer (gs launch --wait-for observer): a test that watches
the bus from the start passes hold=True, subscribes, then calls run.release().
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

from typer.testing import CliRunner

from groundstation.bus import keys
from groundstation.bus.payloads import StatusReport
from groundstation.bus.query import call
from groundstation.bus.session import close_quietly, free_tcp_port, open_session
from groundstation.cli.main import app

START_S = 150.0  # processes import torch: slow on a loaded 2-core machine
GS = [sys.executable, "-m", "groundstation.cli.main"]


class Launched:
    def __init__(self, mission: str, tmp_path: Path, *options: str, timeout_s: float = 240.0, hold: bool = False
                 ) -> None:
        self.endpoint = f"tcp/127.0.0.1:{free_tcp_port()}"
        self.summary_path = tmp_path / "summary.json"
        self.log_dir = tmp_path / "logs"
        self.argv = [*GS, "launch", mission, "--headless", "--listen", self.endpoint, "--summary", str(self.summary_path),
                     "--log-dir", str(self.log_dir), "--timeout", str(timeout_s), "--wait-for", "observer",
                     *options]
        self.timeout_s = timeout_s
        self.hold = hold
        self.process: subprocess.Popen | None = None
        self.session = None
        self.token = None

    def __enter__(self) -> Launched:
        self.process = subprocess.Popen(self.argv, stdout=subprocess.PIPE, stderr=subprocess.STDOUT)
        self.session = open_session(connect=[self.endpoint])
        if not self.hold:
            self.release()
        return self

    def release(self) -> None:
        """Let the mission start: the test's subscriptions are up (the sim waits for this token)."""
        self.token = self.session.liveliness().declare_token(keys.process_alive("observer"))

    def __exit__(self, *exc: object) -> None:
        if self.process.poll() is None:  # a failed test: stop everything as Ctrl-C twice would
            self.process.send_signal(signal.SIGINT)
            self.process.send_signal(signal.SIGINT)
            try:
                self.process.wait(30)
            except subprocess.TimeoutExpired:
                os.kill(self.process.pid, signal.SIGKILL)
                self.process.wait()
        if self.token is not None:
            self.token.undeclare()
        close_quietly(self.session)

    def status(self) -> StatusReport | None:
        answers = call(self.session, keys.CMD_STATUS, None, StatusReport, timeout=2.0)
        return next((a.reply for a in answers if a.reply is not None), None)

    def wait_for(self, predicate, timeout_s: float = START_S, what: str = "the condition") -> StatusReport:
        """Poll gs/cmd/status until predicate(status) holds; fail if the launch ends first."""
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            assert self.process.poll() is None, f"gs launch ended while waiting for {what}: {self.logs()}"
            status = self.status()
            if status is not None and predicate(status):
                return status
            time.sleep(0.2)
        raise AssertionError(f"timed out waiting for {what}; last status {self.status()}")

    def wait_for_phase(self, name: str, timeout_s: float = START_S) -> StatusReport:
        return self.wait_for(lambda s: s.phase == name, timeout_s, f"phase {name}")

    def gs(self, *args: str):
        """An operator command on this mission, in-process (typer's runner): (exit code, output)."""
        result = CliRunner().invoke(app, [*args, "--connect", self.endpoint])
        return result.exit_code, result.output

    def finish(self, timeout_s: float | None = None) -> tuple[int, str, dict | None]:
        """Wait for the launch to end: (exit code, its output, the summary or None)."""
        output = self.process.communicate(timeout=timeout_s or self.timeout_s + 60)[0].decode(errors="replace")
        summary = json.loads(self.summary_path.read_text()) if self.summary_path.exists() else None
        return self.process.returncode, output, summary

    def logs(self) -> str:
        """Every process's log tail (for assertion messages)."""
        parts = []
        for log in sorted(self.log_dir.glob("*.log")):
            lines = [line for line in log.read_text(errors="replace").splitlines() if "zenoh::" not in line]
            parts.append(f"--- {log.name}\n" + "\n".join(lines[-15:]))
        return "\n".join(parts)

    def no_orphans(self) -> bool:
        """No process of this launch is left: a forked child is named gs-<child> and has the launcher's command
        line (which names the hub endpoint), a child in its own interpreter names the endpoint in its own."""
        ps = subprocess.run(["ps", "-eo", "comm=,args="], capture_output=True, text=True).stdout
        return not any(self.endpoint in line and (line.startswith("gs-") or " launch " not in line)
                       for line in ps.splitlines())
