"""docs/bus.md names every key of keys.py and holds the payload tables exactly as the dataclasses print them."""

from __future__ import annotations

import re
from pathlib import Path

from groundstation.bus import keys
from groundstation.bus.reference import markdown

DOC = (Path(__file__).resolve().parents[1] / "docs" / "bus.md").read_text()


def test_payload_tables_match_the_dataclasses():
    found = re.search(r"<!-- reference:begin -->\n(.*?)<!-- reference:end -->", DOC, re.S)
    assert found, "docs/bus.md lost its reference markers"
    assert found[1].strip() == markdown().strip(), (
        "docs/bus.md is out of date: paste the output of `python -m groundstation.bus.reference`")


def test_every_key_is_documented():
    constants = [v for k, v in vars(keys).items() if k.isupper() and isinstance(v, str) and "/" in v]
    templates = [keys.state("ID"), keys.plan("GROUP", "ID"), keys.setpoint("ID"), keys.alive("ID"),
                 keys.worker("WORKER"), keys.worker_rate("WORKER"), keys.assignment("WORKER"), keys.air(80)]
    table = DOC.split("## Keys", 1)[1].split("## Groups", 1)[0]
    for key in constants + templates:
        written = (key.replace("ID", "<id>").replace("GROUP", "<group>").replace("WORKER", "<worker>")
                   .replace("sim/air/80", "sim/air/<channel>"))
        if "*" in written:
            continue  # wildcards are subscriptions of the keys below them
        assert f"`{written}`" in table or f"`{written}` (" in table, f"{written} is not in docs/bus.md's key table"
