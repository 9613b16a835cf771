"""Pooling runs of `gs bench collision` or `gs bench cvar` that flew disjoint trials into one results file.

The protocol's 50 trials per cell at K = 1024 take hours on a small machine (docs/results.md). A run with
`--seed S --trials T` flies trials S .. S + T - 1 (trial b's field is drawn from seed + b, and the sampler and
the process noise from the seed), so runs of one protocol at seeds 0, 10, 20, ... are independent trials that
can be flown in different sessions and pooled afterwards. Every per-cell figure of the results files is a mean
over trials (or the survival's std over trials, or a minimum), so a pooled row is exactly that figure over all
the trials flown. It differs from one batch of as many trials only in the sampler's and the noise's draws, which
each run takes from its own seed.
"""

from __future__ import annotations

import json
import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from groundstation.errors import InputError

# the fields that name a cell of each bench's rows
CELL_KEYS: dict[str, tuple[str, ...]] = {"collision": ("scenario", "method"), "cvar": ("alpha", "dynamic_obstacles")}
# per-cell means over trials (groundstation.experiments.collision.collision_metrics)
TRIAL_MEANS = ("survival_mean", "margin_m", "utilisation", "energy_j", "path_m", "collisions_per_trial")
# protocol fields allowed to differ between the runs: which trials they flew, and how fast
RUN_FIELDS = ("seed", "trials", "threads")
# protocol fields the tables' text reads (collision_markdown, cvar_sweep.sweep_markdown), beyond seed and trials
PROTOCOL_COUNTS = ("agents", "samples", "horizon", "steps", "cvar_samples")
PROTOCOL_NUMBERS: dict[str, tuple[str, ...]] = {"collision": ("dt", "goal_x_m", "alpha"), "cvar": ("dt",)}
# what a cell's key must be: collision's are the names its table prints, cvar's the numbers it sorts and places on
# the heat maps' axes
CELL_KINDS = {"scenario": "name", "method": "name", "alpha": "number", "dynamic_obstacles": "whole number >= 0"}
# whole numbers are multiplied into float sums (trials x mean): past 2**53 a float no longer holds them exactly
MAX_WHOLE = 2**53


def _is_number(value: Any) -> bool:
    """A figure as a bench writes it: a number (a bool is an int to Python), finite (results files write NaN and
    inf as null)."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        return False
    try:
        return math.isfinite(value)
    except OverflowError:  # an integer past float's range
        return False


def _is_whole(value: Any, low: int) -> bool:
    return isinstance(value, int) and not isinstance(value, bool) and low <= value <= MAX_WHOLE


def _is_kind(value: Any, kind: str) -> bool:
    if kind == "name":
        return isinstance(value, str)
    return _is_number(value) if kind == "number" else _is_whole(value, 0)


def read_results(path: Path) -> dict[str, Any]:
    """One results file (DIR/NAME.json) of a bench that can be pooled: every field that pooling and the tables
    read is checked here, so that a file edited by hand or cut short is refused naming the file and the field."""
    try:
        payload = json.loads(path.read_text(encoding="utf-8"))
    except OSError as exc:
        raise InputError(f"cannot read {path}: {exc.strerror or exc}", where="RESULTS") from None
    except UnicodeDecodeError as exc:
        raise InputError(f"{path} is not JSON: not UTF-8 text (byte {exc.object[exc.start]:#04x} at offset "
                         f"{exc.start})", where="RESULTS") from None
    except json.JSONDecodeError as exc:
        raise InputError(f"{path} is not JSON: {exc.msg} at line {exc.lineno}", where="RESULTS") from None
    except RecursionError:
        raise InputError(f"{path} is not a results file: nested too deeply", where="RESULTS") from None
    experiment = payload.get("experiment") if isinstance(payload, dict) else None
    if not isinstance(experiment, str) or experiment not in CELL_KEYS:
        raise InputError(f"{path}: expected the results of {' or '.join(CELL_KEYS)}, found experiment "
                         f"{experiment!r}", where="RESULTS")
    for field in ("protocol", "rows", "planner", "command"):
        if field not in payload:
            raise InputError(f"{path}: no {field!r} field: not a results file of gs bench {experiment}",
                             where="RESULTS")
    protocol, rows = payload["protocol"], payload["rows"]
    _check_protocol(protocol, f"{path}: protocol", experiment)
    _check_planner(payload["planner"], f"{path}: planner", experiment)
    if not isinstance(payload["command"], str):
        raise InputError(f"{path}: command: expected the command line as text, found {payload['command']!r}",
                         where="RESULTS")
    wall = payload.get("wall_time_s")
    if wall is not None and not (_is_number(wall) and wall >= 0):
        raise InputError(f"{path}: wall_time_s: expected seconds (a number >= 0) or null, found {wall!r}",
                         where="RESULTS")
    if not isinstance(rows, list) or not rows:
        raise InputError(f"{path}: rows: expected a list of cells", where="RESULTS")
    seen: set[tuple[Any, ...]] = set()
    for i, row in enumerate(rows):
        where = f"{path}: rows[{i}]"
        _check_row(row, where, experiment, protocol["trials"])
        if _cell(row, experiment) in seen:
            raise InputError(f"{where}: the cell {_cell(row, experiment)} appears twice", where="RESULTS")
        seen.add(_cell(row, experiment))
    return payload


def _check_protocol(protocol: Any, where: str, experiment: str) -> None:
    """The run's protocol: its trial span (seed, trials) and what the tables' text says of it."""
    if not isinstance(protocol, dict):
        raise InputError(f"{where}: expected a mapping, found {type(protocol).__name__}", where="RESULTS")
    if not _is_whole(protocol.get("seed"), 0):
        raise InputError(f"{where}.seed: expected a whole number >= 0, {_found(protocol, 'seed')}", where="RESULTS")
    # a run of no trials (or fewer) has no means to weigh, and a negative count would shift the pooled ones
    for field in ("trials", *PROTOCOL_COUNTS):
        if not _is_whole(protocol.get(field), 1):
            raise InputError(f"{where}.{field}: expected a positive whole number, {_found(protocol, field)}",
                             where="RESULTS")
    for field in PROTOCOL_NUMBERS[experiment]:
        if not _is_number(protocol.get(field)):
            raise InputError(f"{where}.{field}: expected a number, {_found(protocol, field)}", where="RESULTS")


def _found(mapping: dict[str, Any], field: str) -> str:
    return f"found {mapping[field]!r}" if field in mapping else "missing"


def _check_planner(planner: Any, where: str, experiment: str) -> None:
    """The planner record compared between the runs: collision keeps one mapping per method, cvar one."""
    if not isinstance(planner, dict):
        raise InputError(f"{where}: expected a mapping", where="RESULTS")
    if experiment == "collision":
        for method, cfg in planner.items():
            if not isinstance(cfg, dict):
                raise InputError(f"{where}.{method}: expected a mapping, found {cfg!r}", where="RESULTS")


def _check_row(row: Any, where: str, experiment: str, trials: int) -> None:
    """A cell as the bench writes it: its keys, its trials (the protocol's) and a number for every figure pooled."""
    if not isinstance(row, dict):
        raise InputError(f"{where}: expected a mapping, found {type(row).__name__}", where="RESULTS")
    for key in CELL_KEYS[experiment]:
        if key not in row:
            raise InputError(f"{where}.{key}: missing", where="RESULTS")
        if not _is_kind(row[key], CELL_KINDS[key]):
            raise InputError(f"{where}.{key}: expected a {CELL_KINDS[key]}, found {row[key]!r}", where="RESULTS")
    if isinstance(row.get("trials"), bool) or row.get("trials") != trials:
        raise InputError(f"{where}.trials: expected the protocol's {trials}, found {row.get('trials')!r}",
                         where="RESULTS")
    for key in (*TRIAL_MEANS, "survival_std", "min_separation_m"):
        value = row.get(key)
        if key == "min_separation_m" and value is None:  # no two agents ever met
            continue
        if not _is_number(value):
            raise InputError(f"{where}.{key}: expected a number, found {value!r}", where="RESULTS")


def _without(mapping: dict[str, Any], fields: Sequence[str]) -> dict[str, Any]:
    return {k: v for k, v in mapping.items() if k not in fields}


def _planners_without_seed(planner: dict[str, Any], experiment: str) -> dict[str, Any]:
    """The planner record less its seed (the run's): collision keeps one per method, cvar one."""
    if experiment == "collision":
        return {method: _without(cfg, ("seed",)) for method, cfg in planner.items()}
    return _without(planner, ("seed",))


def check_poolable(runs: Sequence[tuple[Path, dict[str, Any]]]) -> None:
    """Raise InputError unless the runs are of one bench and protocol and flew disjoint trials."""
    if len(runs) < 2:
        raise InputError(f"expected at least two results files to pool, found {len(runs)}", where="RESULTS")
    (first_path, first), rest = runs[0], runs[1:]
    experiment = first["experiment"]
    protocol = _without(first["protocol"], RUN_FIELDS)
    planner = _planners_without_seed(first["planner"], experiment)
    cells = {_cell(r, experiment) for r in first["rows"]}  # each file's cells are unique (read_results)
    for path, payload in rest:
        if payload["experiment"] != experiment:
            raise InputError(f"{path} holds gs bench {payload['experiment']}, {first_path} gs bench {experiment}",
                             where="RESULTS")
        other = _without(payload["protocol"], RUN_FIELDS)
        for field in sorted(set(protocol) | set(other)):
            if protocol.get(field) != other.get(field):
                raise InputError(f"protocol.{field}: {first_path} has {protocol.get(field)!r}, {path} has "
                                 f"{other.get(field)!r}; only seed, trials and threads may differ", where="RESULTS")
        if _planners_without_seed(payload["planner"], experiment) != planner:
            raise InputError(f"planner: {path} flew other planner settings than {first_path}", where="RESULTS")
        if {_cell(r, experiment) for r in payload["rows"]} != cells:
            raise InputError(f"rows: {path} holds other cells than {first_path}", where="RESULTS")
    spans = sorted((p["protocol"]["seed"], p["protocol"]["seed"] + p["protocol"]["trials"], path) for path, p in runs)
    for (_, end, path), (start, _, later) in zip(spans, spans[1:]):
        if start < end:
            raise InputError(f"protocol.seed: {path} and {later} share trials {start}..{end - 1} (a run at "
                             f"--seed S --trials T flies trials S..S+T-1)", where="RESULTS")


def _cell(row: dict[str, Any], experiment: str) -> tuple[Any, ...]:
    return tuple(row[k] for k in CELL_KEYS[experiment])


def pool_rows(rows: Sequence[dict[str, Any]]) -> dict[str, Any]:
    """One cell's rows of disjoint trials -> the row of all of them (each mean weighted by its trials)."""
    trials = sum(r["trials"] for r in rows)
    pooled = {**rows[0], "trials": trials}
    for key in TRIAL_MEANS:
        pooled[key] = sum(r[key] * r["trials"] for r in rows) / trials
    # population std over all trials, from each run's mean and std: E[x^2] - E[x]^2
    square = sum((r["survival_std"] ** 2 + r["survival_mean"] ** 2) * r["trials"] for r in rows) / trials
    pooled["survival_std"] = math.sqrt(max(0.0, square - pooled["survival_mean"] ** 2))
    # results files write an infinite separation (no two agents ever met) as null
    separations = [r["min_separation_m"] for r in rows if r["min_separation_m"] is not None]
    pooled["min_separation_m"] = min(separations) if separations else None
    return pooled


def pool(runs: Sequence[tuple[Path, dict[str, Any]]]) -> dict[str, Any]:
    """The payload of all the runs' trials (check_poolable first): the lowest seed's run with its rows pooled per
    cell, its protocol counting every trial, and each run under `pooled_from`."""
    check_poolable(runs)
    ordered = sorted(runs, key=lambda run: run[1]["protocol"]["seed"])
    first = ordered[0][1]  # the lowest seed's: the pooled protocol's first trial, and its planner record
    experiment = first["experiment"]
    by_cell: dict[tuple[Any, ...], list[dict[str, Any]]] = {}
    for _, payload in runs:
        for row in payload["rows"]:
            by_cell.setdefault(_cell(row, experiment), []).append(row)
    protocol = {**first["protocol"], "trials": sum(p["protocol"]["trials"] for _, p in runs)}
    protocol.pop("threads", None)  # each run's own is under pooled_from
    return {
        **{k: v for k, v in first.items() if k not in ("command", "rows", "wall_time_s", "figures", "alpha_table")},
        "protocol": protocol,
        "rows": [pool_rows(by_cell[_cell(r, experiment)]) for r in first["rows"]],
        "pooled_from": [{"path": str(path), "command": p["command"], "seed": p["protocol"]["seed"],
                         "trials": p["protocol"]["trials"], "threads": p["protocol"].get("threads"),
                         "wall_time_s": p.get("wall_time_s")} for path, p in ordered],
        "wall_time_s": sum(p.get("wall_time_s") or 0.0 for _, p in runs),
    }


def pooled_markdown(payload: dict[str, Any]) -> str:
    """The lines that say which runs a pooled table is made of."""
    # a blank line first: the text follows a table, which would take a line right after it for a row
    lines = ["", "", f"Pooled from {len(payload['pooled_from'])} runs of disjoint trials "
                     f"({payload['protocol']['trials']} per cell in all; groundstation/experiments/pooling.py):", ""]
    for run in payload["pooled_from"]:
        first, last = run["seed"], run["seed"] + run["trials"] - 1
        wall = run["wall_time_s"]
        lines.append(f"- trials {first}..{last}: `{run['command']}`" + ("" if wall is None else f", {wall:.0f} s"))
    return "\n".join(lines)
