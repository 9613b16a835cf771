"""Screenshots of the real viewer: rerun's web viewer, served on loopback, rendered by headless Chromium.

    gs dashboard screenshot run.rrd --out docs/img/dashboard/run.png

The viewer is ready when its page has started (the "Loading" text is gone) and two screenshots a
`poll_s` apart are identical (everything streamed in has been drawn), or, given a `ready` test of
the PNG, as soon as a screenshot passes it; at the latest at `timeout_s`.
"""

from __future__ import annotations

import io
import tempfile
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.compute as pc
from rerun.chunk import Chunk, RrdReader

from groundstation.dashboard.blueprint import SIM_TIME, build_blueprint
from groundstation.dashboard.browser import HeadlessChromium
from groundstation.dashboard.settings import DrawSettings
from groundstation.dashboard.urls import web_viewer_url
from groundstation.dashboard.viewer import free_ports, serve_web

_STARTED_JS = "document.title.includes('Rerun') && !document.body.innerText.includes('Loading')"


@dataclass
class Screenshot:
    """A saved screenshot: its path, how long the viewer took (s), whether it settled (or passed `ready`)
    before the timeout, the page title, and the page's console errors and warnings (for a blank page)."""

    path: Path
    waited_s: float
    settled: bool
    title: str = ""
    console: list[str] = field(default_factory=list)


def screenshot_url(url: str, out: str | Path, *, width: int = 1400, height: int = 900, timeout_s: float = 90.0,
                   poll_s: float = 1.5, min_wait_s: float = 3.0,
                   ready: Callable[[bytes], bool] | None = None) -> Screenshot:
    """Load `url` in headless Chromium and save a PNG of it to `out` once it has settled (or passes `ready`)."""
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    start = time.monotonic()
    with HeadlessChromium(width=width, height=height) as browser:
        browser.open(url)
        previous, png, settled = None, b"", False
        while time.monotonic() - start < timeout_s:
            time.sleep(poll_s)  # the viewer renders on its own; look again after a while
            if not browser.evaluate(_STARTED_JS):
                continue
            png = browser.screenshot()
            if ready is not None and ready(png):
                settled = True
                break
            if ready is None and png == previous and time.monotonic() - start >= min_wait_s:
                settled = True
                break
            previous = png
        if not png:
            png = browser.screenshot()
        out.write_bytes(png)
        return Screenshot(out, time.monotonic() - start, settled, browser.evaluate("document.title") or "",
                          list(browser.console))


def screenshot_recording(rrd: str | Path, out: str | Path, *, width: int = 1400, height: int = 900,
                         timeout_s: float = 90.0, until_s: float | None = None) -> Screenshot:
    """Serve `rrd` with rerun's web viewer on free loopback ports and save a screenshot of it to `out`.

    The viewer follows the newest data, so it shows the end of the recording; until_s shows it as it
    was at that sim_time instead (a copy cut there is served, with the dashboard's blueprint).
    """
    grpc_port, web_port = free_ports(2)
    with tempfile.TemporaryDirectory(prefix="gs-screenshot-") as tmp:
        files = [Path(rrd)] if until_s is None else _cut(Path(rrd), until_s, Path(tmp))
        server = serve_web(grpc_port=grpc_port, web_port=web_port, recordings=files)
        try:
            return screenshot_url(web_viewer_url(web_port, grpc_port), out, width=width, height=height,
                                  timeout_s=timeout_s)
        finally:
            server.stop()


def _cut(rrd: Path, until_s: float, directory: Path) -> list[Path]:
    """A copy of the recording without the rows stamped after until_s, and the dashboard's blueprint framed
    on the recorded arena, as [recording.rrd, blueprint.rbl] in `directory`."""
    reader = RrdReader(rrd)
    entry = reader.recordings()[0]
    limit = int(round(until_s * 1e9))

    def rows_until(chunk: Chunk) -> list[Chunk]:
        batch = chunk.to_record_batch()
        if SIM_TIME not in batch.schema.names:
            return [chunk]  # static, or untimed: kept
        kept = batch.filter(pc.less_equal(batch.column(SIM_TIME).cast(pa.int64()), limit))
        return Chunk.from_record_batch(kept) if kept.num_rows else []

    recording, blueprint = directory / "recording.rrd", directory / "blueprint.rbl"
    reader.stream().flat_map(rows_until).write_rrd(recording, application_id=entry.application_id,
                                                   recording_id=entry.recording_id)
    corners = [np.asarray(s, dtype=np.float64).reshape(-1, 3)
               for c in RrdReader(rrd).stream().filter(content="/world/arena/**")
               for strips in c.to_record_batch().column("LineStrips3D:strips").to_pylist() if strips
               for s in strips]
    settings = DrawSettings()
    if corners:
        points = np.concatenate(corners)
        settings = DrawSettings(arena=(*points[:, :2].min(0), *points[:, :2].max(0)), floor=float(points[:, 2].min()),
                                ceiling=float(points[:, 2].max()))
    build_blueprint(settings).save(entry.application_id, blueprint)
    return [recording, blueprint]


def colour_fraction(png: bytes | str | Path, rgb: tuple[int, int, int], tolerance: int = 40) -> float:
    """Fraction of the image's pixels within `tolerance` (per channel) of `rgb`: how much of a colour is drawn."""
    from PIL import Image

    data = png if isinstance(png, bytes) else Path(png).read_bytes()
    pixels = np.asarray(Image.open(io.BytesIO(data)).convert("RGB"), dtype=np.int16)
    return float((np.abs(pixels - np.asarray(rgb, dtype=np.int16)).max(axis=-1) <= tolerance).mean())
