"""The rerun live dashboard (docs/dashboard.md).

    from groundstation.dashboard import BusOptions, run_dashboard, Dashboard   # the live process
    from groundstation.dashboard import log_batch_trial                         # a batch-sim trial -> .rrd
    from groundstation.dashboard import read_rrd                                # a recording, read back
    from groundstation.dashboard import screenshot_recording                    # an .rrd -> PNG (web viewer + Chromium)
"""

from groundstation.dashboard.app import BusOptions, Dashboard, fetch_mission, run_dashboard
from groundstation.dashboard.batch import log_batch_trial
from groundstation.dashboard.blueprint import build_blueprint
from groundstation.dashboard.recorder import Recorder
from groundstation.dashboard.rrd import RrdContents, read_rrd
from groundstation.dashboard.screenshot import screenshot_recording

__all__ = [
    "BusOptions", "Dashboard", "Recorder", "RrdContents", "build_blueprint", "fetch_mission", "log_batch_trial",
    "read_rrd", "run_dashboard", "screenshot_recording",
]
