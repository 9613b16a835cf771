"""The rerun live dashboard (docs/dashboard.md).

    from groundstation.dashboard import BusOptions, run_dashboard, Dashboard   # the live process
    from groundstation.dashboard import log_batch_trial                         # a batch-sim trial -> .rrd
    from groundstation.dashboard import read_rrd                                # a recording, read back
    from groundstation.dashboard import screenshot_recording                    # an .rrd -> PNG (web viewer + Chromium)

Names load on first use (PEP 562), so that importing a light submodule (urls) or the `gs` CLI does
not pull in rerun and torch.
"""

from __future__ import annotations

import importlib
from typing import Any

_EXPORTS = {
    "BusOptions": "app",  # groundstation.processes.common.BusOptions, as every process takes it
    "Dashboard": "app", "fetch_mission": "app", "fetch_status": "app", "run_dashboard": "app",
    "log_batch_trial": "batch", "build_blueprint": "blueprint", "Recorder": "recorder",
    "RrdContents": "rrd", "read_rrd": "rrd", "screenshot_recording": "screenshot",
}
__all__ = sorted(_EXPORTS)


def __getattr__(name: str) -> Any:
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module 'groundstation.dashboard' has no attribute {name!r}")
    return getattr(importlib.import_module(f"groundstation.dashboard.{module}"), name)
