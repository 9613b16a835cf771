"""Latency samples (ms) and their percentiles, over a stats window and over the whole run."""

from __future__ import annotations

import numpy as np


class LatencySamples:
    """Append samples in ms; `percentiles()` -> (p50, p95) or (None, None) without samples."""

    def __init__(self) -> None:
        self._values: list[float] = []

    def add(self, value_ms: float) -> None:
        self._values.append(float(value_ms))

    def extend(self, other: LatencySamples) -> None:
        self._values.extend(other._values)

    def __len__(self) -> int:
        return len(self._values)

    def percentiles(self) -> tuple[float | None, float | None]:
        if not self._values:
            return None, None
        p50, p95 = np.percentile(np.asarray(self._values), [50, 95])
        return float(p50), float(p95)

    def mean_max(self) -> tuple[float | None, float | None]:
        if not self._values:
            return None, None
        return float(np.mean(self._values)), float(np.max(self._values))

    def clear(self) -> None:
        self._values.clear()
