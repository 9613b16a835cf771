"""Where each running `gs launch` leaves its hub endpoint, so that `gs status`, `gs kill` and a joining
`gs worker` find the bus without --connect. One file per launch (named by its pid, holding the endpoint and the
mission), so that a second launch on the machine neither hides the first nor, when it ends, takes the first's
file with it; with two running, a command without --connect is refused, naming both, rather than reaching
whichever started last. A module of its own: the operator's commands read it without importing the launcher
(and with it the planner and torch)."""

from __future__ import annotations

import os
import tempfile
from dataclasses import dataclass
from pathlib import Path

from groundstation.bus.session import check_endpoint
from groundstation.errors import InputError

MAX_PID = 2**22  # Linux's pid_max ceiling (4194304): a file named past it no launcher wrote


@dataclass(frozen=True)
class RunningLaunch:
    """A live `gs launch`: its pid, hub endpoint and mission name, from its file."""

    pid: int
    endpoint: str
    mission: str

    def __str__(self) -> str:
        return f"{self.mission} (gs launch pid {self.pid}, --connect {self.endpoint})"


def hub_dir() -> Path:
    """The folder the running launches write their hub files to (one per user)."""
    return Path(tempfile.gettempdir()) / f"groundstation-{os.getuid()}" / "hubs"


def register(endpoint: str, mission: str) -> Path:
    """This process's hub file (the launcher's; it removes it when it ends), written whole or not at all: a
    command reading it meanwhile must not find it half written."""
    path = hub_dir() / str(os.getpid())
    path.parent.mkdir(parents=True, exist_ok=True)
    partial = path.with_name(f".{path.name}.partial")
    partial.write_text(f"{endpoint}\n{mission}\n", encoding="utf-8")
    os.replace(partial, path)
    return path


def _started_s(pid: int) -> float | None:
    """When process `pid` started (Unix time, from Linux's /proc), or None where that cannot be read."""
    try:
        fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
        boot = next(float(line.split()[1]) for line in Path("/proc/stat").read_text().splitlines()
                    if line.startswith("btime "))
        return boot + int(fields[19]) / os.sysconf("SC_CLK_TCK")  # field 22, starttime, in clock ticks
    except (OSError, ValueError, IndexError, StopIteration):
        return None


def _alive(pid: int, written_s: float) -> bool:
    """Process `pid` runs and is the one that wrote the file at written_s (a pid the kernel gave to a new process
    after a launcher was SIGKILLed is not)."""
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # someone else's process: alive
        pass
    started = _started_s(pid)
    return started is None or started <= written_s + 1.0  # the boot time is whole seconds


def running_launches(folder: Path | None = None) -> list[RunningLaunch]:
    """The launches whose process lives, by pid (a file a killed launcher left behind is removed). InputError
    naming the file when one holds something no launch writes (binary, not an endpoint), rather than a traceback
    or an error that blames a --connect nobody gave."""
    folder = hub_dir() if folder is None else folder
    try:
        paths = sorted(folder.iterdir())
    except OSError:
        return []
    launches = []
    for path in paths:
        if not (path.name.isascii() and path.name.isdigit() and 0 < int(path.name) <= MAX_PID):
            continue  # not a launcher's: pid 0 is "this process group" to os.kill, and 10**20 overflowed it
        try:
            if not _alive(int(path.name), path.stat().st_mtime):
                path.unlink(missing_ok=True)  # its launcher is gone: nothing will remove it
                continue
            lines = path.read_text(encoding="utf-8").splitlines()
        except OSError:
            continue  # removed as it ended
        except UnicodeDecodeError:
            lines = ["<binary>"]
        endpoint, mission = (lines + ["", ""])[:2]
        try:
            check_endpoint(endpoint.strip(), str(path))
        except InputError:
            shown = endpoint if len(endpoint) <= 80 else endpoint[:77] + "..."
            raise InputError(f"holds {shown!r}, not the endpoint of a gs launch: remove the file, or give --connect",
                             where=str(path)) from None
        launches.append(RunningLaunch(int(path.name), endpoint.strip(), mission.strip() or "?"))
    return launches


def default_connect() -> tuple[str, ...]:
    """The hub endpoint of the one running launch, or () when there is none; InputError when several run."""
    launches = running_launches()
    if len(launches) > 1:
        raise InputError(f"{len(launches)} gs launch are running on this machine: "
                         f"{'; '.join(map(str, launches))}: give --connect to choose one", where="--connect")
    return tuple(launch.endpoint for launch in launches)
