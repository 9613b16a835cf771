"""Latency samples (ms) and their percentiles, over a stats window and over the whole run."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from groundstation.bus.payloads import LATENCY_STAGES, LatencyStage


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


def stages_line(stages: Sequence[LatencyStage]) -> str:
    """The line gs status and gs launch print under a wall-clock run: each stage's p50 / p95 (LatencyStage.text)."""
    return "latency over the run by stage, p50 / p95 ms: " + ", ".join(stage.text() for stage in stages)


class StageSamples:
    """The mocap-frame-to-drone latency of realtime setpoints by stage (LatencyStage), ms over the run, and the
    planning stage's CPU time."""

    def __init__(self) -> None:
        self._samples = {stage: LatencySamples() for stage in LATENCY_STAGES}
        self._planning_cpu = LatencySamples()

    def add(self, tracking_ms: float, planning_ms: float, delivery_ms: float,
            planning_cpu_ms: float | None = None) -> None:
        """One setpoint's stages; planning_cpu_ms None from a worker that does not send it (its stage then has
        no CPU figures once any setpoint lacked one)."""
        for stage, ms in zip(self._samples, (tracking_ms, planning_ms, delivery_ms)):
            self._samples[stage].add(ms)
        if planning_cpu_ms is not None:
            self._planning_cpu.add(planning_cpu_ms)

    def stages(self) -> tuple[LatencyStage, ...]:
        """p50 and p95 of each stage; () before the first sample."""
        out = []
        for stage, samples in self._samples.items():
            p50, p95 = samples.percentiles()
            if p50 is not None and p95 is not None:  # all three or none: each setpoint adds to every stage
                cpu50, cpu95 = self._planning_cpu.percentiles() if self._cpu_complete(stage) else (None, None)
                out.append(LatencyStage(stage=stage, p50_ms=p50, p95_ms=p95,  # type: ignore[arg-type]
                                        cpu_p50_ms=cpu50, cpu_p95_ms=cpu95))
        return tuple(out)

    def _cpu_complete(self, stage: str) -> bool:
        # percentiles of the CPU time over fewer setpoints than the stage's would not be of the same setpoints
        return stage == "planning" and len(self._planning_cpu) == len(self._samples[stage])
