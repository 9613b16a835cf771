"""Start-up cost: what each process and command imports before it does anything.

- Only the tracker imports filterpy: filterpy's package imports scipy.stats, 1.5 s of CPU per process on the
  2-core machine, paid by every process `gs launch` spawns at once. The sim, radio manager, sequencer and
  workers load the same mission and its checks, but never run a filterpy filter.
- The operator's commands (`gs kill`, `gs status`, ...) do not import torch (about 2 s): only `gs bench` and
  `gs patterns` need it, and `gs` loads those groups when they are named.
"""

from __future__ import annotations

import subprocess
import sys

PROBE = """
import importlib, sys
from groundstation.mission import load_mission
load_mission("mission_files/aero.yaml")
for process in ("sim", "radio", "sequencer", "worker", "tracker"):
    importlib.import_module(f"groundstation.processes.{process}")
    print(process, " ".join(m for m in ("filterpy", "scipy.stats") if m in sys.modules))
"""


def test_processes_that_run_no_filterpy_filter_start_without_importing_it():
    done = subprocess.run([sys.executable, "-c", PROBE], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    imported = dict(line.partition(" ")[::2] for line in done.stdout.splitlines())
    assert imported == {"sim": "", "radio": "", "sequencer": "", "worker": "",
                        "tracker": "filterpy scipy.stats"}  # the probe sees it where it is used


CLI_PROBE = """
import sys
import typer
from typer.testing import CliRunner
from groundstation.bus.session import free_tcp_port
from groundstation.cli.main import app
for command in (["kill", "cf1"], ["status"], ["land"]):  # run through to the bus: nothing answers there
    result = CliRunner().invoke(app, [*command, "--connect", f"tcp/127.0.0.1:{free_tcp_port()}", "--timeout", "0.2"])
    print(result.exit_code, "torch" in sys.modules)
group = typer.main.get_command(app)
print(group.get_command(typer.Context(group), "bench").get_command(typer.Context(group), "sysu") is not None,
      "torch" in sys.modules)
"""


def test_the_operator_commands_run_without_torch_and_bench_loads_when_named():
    done = subprocess.run([sys.executable, "-c", CLI_PROBE], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert done.stdout.split() == ["1", "False"] * 3 + ["True", "True"]  # exit 1: no mission is running
