"""Where a running `gs launch` leaves its hub endpoint, so that `gs status`, `gs kill` and a joining `gs worker`
find the bus without --connect. A module of its own: the operator's commands read it without importing the
launcher (and with it the planner and torch)."""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

from groundstation.bus.session import check_endpoint
from groundstation.errors import InputError


def hub_file() -> Path:
    """The file a running launch writes its hub endpoint to (one per user)."""
    return Path(tempfile.gettempdir()) / f"groundstation-{os.getuid()}" / "hub"


def default_connect() -> tuple[str, ...]:
    """The endpoint of the running launch (hub file), or () when there is none; InputError naming the file when it
    holds something no launch writes (binary, several lines, not an endpoint), rather than a traceback or an
    error that blames a --connect nobody gave."""
    path = hub_file()
    try:
        endpoint = path.read_text(encoding="utf-8").strip()
    except OSError:
        return ()
    except UnicodeDecodeError:
        endpoint = "<binary>"
    if not endpoint:
        return ()
    try:
        return (check_endpoint(endpoint, str(path)),)
    except InputError:
        shown = endpoint if len(endpoint) <= 80 else endpoint[:77] + "..."
        raise InputError(f"holds {shown!r}, not the endpoint of a gs launch: remove the file, or give --connect",
                         where=str(path)) from None
