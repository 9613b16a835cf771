"""Reading a dashboard recording back with rerun's own reader (rerun.chunk.RrdReader), for tests and checks.

    rrd = read_rrd("run.rrd")
    rrd.entity_paths                                  # {"world/drones/cf1", "log/phase", ...}
    rrd.points("world/drones/cf1")                    # [(sim_time_s, positions [K, 3]), ...] in time order
    rrd.scalars("telemetry/formation/default/coverage")
    rrd.texts("log")                                  # [(sim_time_s, entity, level, text), ...] under log/

Entity paths are written without the leading "/" (as groundstation.dashboard.scene names them).
Times are seconds on the sim_time timeline (None for rows logged without one, e.g. static data).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pyarrow as pa
from rerun.chunk import RrdReader

from groundstation.dashboard.blueprint import SIM_TIME


ROW_ID = "rerun.controls.RowId"


@dataclass(frozen=True)
class Row:
    """One logged row of one entity: its sim_time (s, None when static or untimed), its row id (rerun's
    TUID: bytes that sort in logging order; the viewer breaks ties at equal times with it) and values."""

    sim_time_s: float | None
    row_id: bytes
    static: bool
    values: dict[str, Any]


class RrdContents:
    """Every row of the first recording in an .rrd, grouped by entity path and sorted by sim_time, then by
    logging order (what the viewer shows at a time is the last row logged for it)."""

    def __init__(self, path: str | Path) -> None:
        reader = RrdReader(path)
        self.path = Path(path)
        self.recording_ids = [entry.recording_id for entry in reader.recordings()]
        self.has_blueprint = bool(reader.blueprints())
        self._rows: dict[str, list[Row]] = {}
        for chunk in reader.stream():
            batch = chunk.to_record_batch()
            entity = str(chunk.entity_path).lstrip("/")
            names = batch.schema.names
            if SIM_TIME in names:
                times = batch.column(SIM_TIME).cast(pa.int64()).to_pylist()
                times = [None if t is None else t / 1e9 for t in times]
            else:
                times = [None] * batch.num_rows
            row_ids = batch.column(ROW_ID).to_pylist()
            components = [n for n in names if ":" in n]
            columns = {n: batch.column(n).to_pylist() for n in components}
            static = chunk.is_static
            rows = self._rows.setdefault(entity, [])
            for i, t in enumerate(times):
                rows.append(Row(t, row_ids[i], static,
                                {n: columns[n][i] for n in components if columns[n][i] is not None}))
        for rows in self._rows.values():
            rows.sort(key=lambda r: (r.sim_time_s is not None, r.sim_time_s or 0.0, r.row_id))

    @property
    def entity_paths(self) -> set[str]:
        return {e for e in self._rows if not e.startswith("__")}

    def rows(self, entity: str) -> list[Row]:
        """All rows of `entity` (KeyError naming the known entities under its parent if it has none)."""
        if entity not in self._rows:
            parent = entity.rsplit("/", 1)[0]
            near = sorted(e for e in self._rows if e.startswith(parent))
            raise KeyError(f"no entity {entity!r} in {self.path}; under {parent!r}: {near}")
        return self._rows[entity]

    def timed(self, entity: str, component: str) -> list[tuple[float | None, Any]]:
        """(sim_time_s, value) of every row of `entity` that has `component` (e.g. 'Points3D:positions')."""
        return [(r.sim_time_s, r.values[component]) for r in self.rows(entity) if component in r.values]

    def points(self, entity: str) -> list[tuple[float | None, np.ndarray]]:
        """Points3D positions [K, 3] m per row."""
        return [(t, np.asarray(v, dtype=np.float64).reshape(-1, 3)) for t, v in self.timed(entity, "Points3D:positions")]

    def strips(self, entity: str) -> list[tuple[float | None, list[np.ndarray]]]:
        """LineStrips3D strips (each [K, 3] m) per row."""
        return [(t, [np.asarray(s, dtype=np.float64).reshape(-1, 3) for s in v])
                for t, v in self.timed(entity, "LineStrips3D:strips")]

    def scalars(self, entity: str) -> list[tuple[float | None, float]]:
        """The Scalars value the viewer shows at each time one was logged (the last row logged for that
        time wins: the dashboard draws a frame again when a late pattern changes it)."""
        shown: dict[float | None, float] = {}
        for t, v in self.timed(entity, "Scalars:scalars"):
            shown[t] = float(v[0])
        return list(shown.items())

    def colours(self, entity: str) -> list[tuple[float | None, tuple[int, int, int]]]:
        """The Points3D colour the viewer shows at each time a colour was logged (the last row logged for
        that time wins), as (r, g, b) of the first point (rerun stores 0xRRGGBBAA)."""
        shown: dict[float | None, int] = {}
        for t, v in self.timed(entity, "Points3D:colors"):
            shown[t] = int(v[0])
        return [(t, ((c >> 24) & 255, (c >> 16) & 255, (c >> 8) & 255)) for t, c in shown.items()]

    def texts(self, prefix: str = "log") -> list[tuple[float | None, str, str | None, str]]:
        """(sim_time_s, entity, level, text) of every TextLog row under `prefix`, in time order."""
        out = []
        for entity, rows in self._rows.items():
            if entity != prefix and not entity.startswith(prefix + "/"):
                continue
            for r in rows:
                if "TextLog:text" in r.values:
                    level = r.values.get("TextLog:level")
                    out.append((r.sim_time_s, entity, level[0] if level else None, r.values["TextLog:text"][0]))
        return sorted(out, key=lambda x: (x[0] is not None, x[0] or 0.0))


def read_rrd(path: str | Path) -> RrdContents:
    """The recording in `path` (see RrdContents)."""
    return RrdContents(path)
