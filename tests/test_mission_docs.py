"""docs/missions.md holds the field reference exactly as the schema prints it, so the page stays true."""

from __future__ import annotations

import re
from pathlib import Path

from groundstation.mission.reference import markdown

DOC = Path(__file__).resolve().parents[1] / "docs" / "missions.md"


def test_reference_tables_in_the_docs_match_the_schema():
    text = DOC.read_text()
    found = re.search(r"<!-- reference:begin -->\n(.*?)<!-- reference:end -->", text, re.S)
    assert found, "docs/missions.md lost its reference markers"
    assert found[1].strip() == markdown().strip(), (
        "docs/missions.md is out of date: paste the output of `python -m groundstation.mission.reference`")
