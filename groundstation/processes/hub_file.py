"""Where a running `gs launch` leaves its hub endpoint, so that `gs status`, `gs kill` and a joining `gs worker`
find the bus without --connect. A module of its own: the operator's commands read it without importing the
launcher (and with it the planner and torch)."""

from __future__ import annotations

import os
import tempfile
from pathlib import Path


def hub_file() -> Path:
    """The file a running launch writes its hub endpoint to (one per user)."""
    return Path(tempfile.gettempdir()) / f"groundstation-{os.getuid()}" / "hub"


def default_connect() -> tuple[str, ...]:
    """The endpoint of the running launch (hub file), or () when there is none."""
    try:
        endpoint = hub_file().read_text(encoding="utf-8").strip()
    except OSError:
        return ()
    return (endpoint,) if endpoint else ()
