"""Results files of every `gs bench NAME` (EVALUATION.md, "Results files").

`DIR/NAME.json` holds the figures (fractions as fractions), `DIR/NAME.md` a table for people
with the paper's numbers beside ours.
"""

from __future__ import annotations

import json
import math
import shlex
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any


def invoked_command() -> str:
    """The command line as the user typed it, with the program shown as `gs`."""
    args = [shlex.quote(a) for a in sys.argv[1:]]
    return " ".join(["gs", *args])


def _clean(value: Any) -> Any:
    """JSON-safe copy: tuples to lists, NaN / inf to None (JSON has neither)."""
    if isinstance(value, dict):
        return {k: _clean(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_clean(v) for v in value]
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def write_results(out_dir: str | Path, name: str, payload: dict[str, Any], markdown: str) -> tuple[Path, Path]:
    """Write DIR/NAME.json and DIR/NAME.md (creating DIR) -> their paths."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    json_path, md_path = out / f"{name}.json", out / f"{name}.md"
    json_path.write_text(json.dumps(_clean(payload), indent=2) + "\n")
    md_path.write_text(markdown if markdown.endswith("\n") else markdown + "\n")
    return json_path, md_path


def percent(value: float | None, std: float | None = None) -> str:
    """0.977 -> '97.7', with ' ± 0.5' when a std is given; '–' for a missing value."""
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "–"
    return f"{100 * value:.1f}" + (f" ± {100 * std:.1f}" if std is not None and math.isfinite(std) else "")


def number(value: float | None, digits: int = 2) -> str:
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "–"
    return f"{value:.{digits}f}"


def markdown_table(header: Sequence[str], rows: Sequence[Sequence[str]]) -> str:
    """A GitHub Markdown table."""
    lines = ["| " + " | ".join(header) + " |", "|" + "|".join("---" for _ in header) + "|"]
    lines += ["| " + " | ".join(row) + " |" for row in rows]
    return "\n".join(lines)
