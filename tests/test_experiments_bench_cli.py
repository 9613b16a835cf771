"""`gs bench formation` end to end on a tiny protocol, and the benches' errors."""

import json
import sys

import pytest
from typer.testing import CliRunner

from groundstation.cli.main import app, main

runner = CliRunner()


def test_formation_smoke_writes_results_with_the_evaluation_fields(tmp_path, monkeypatch):
    out = tmp_path / "tmp"
    args = ["bench", "formation", "--trials", "1", "--patterns", "circle", "--steps", "5", "--samples", "64", "--out", str(out)]
    # the results record the command line as typed; under CliRunner sys.argv is pytest's own
    monkeypatch.setattr(sys, "argv", [".venv/bin/gs", *args])
    res = runner.invoke(app, args)
    assert res.exit_code == 0, res.output
    data = json.loads((out / "formation.json").read_text())
    assert data["experiment"] == "formation" and data["command"] == "gs " + " ".join(args)
    assert {"agents": 30, "trials": 1, "steps": 5, "samples": 64, "horizon": 15, "seed": 0}.items() <= data["protocol"].items()
    assert [(r["pattern"], r["method"]) for r in data["rows"]] == [("circle", m) for m in ("attraction", "repulsion", "baseline")]
    for row in data["rows"]:
        for key in ("trials", "coverage_mean", "coverage_std", "uniformity_mean", "uniformity_std", "convergence_step", "min_separation_m"):
            assert key in row
        assert 0.0 <= row["coverage_mean"] <= 1.0  # a fraction, not a percentage
    assert {p["method"] for p in data["paper"]} == {"attraction", "repulsion", "baseline"}
    assert data["paper"][0]["coverage_mean"] == 0.919
    assert data["wall_time_s"] > 0
    md = (out / "formation.md").read_text()
    assert "coverage % (paper)" in md and "91.9" in md
    assert (out / "formation_circle_attraction.png").stat().st_size > 0
    assert str(out / "formation.json") in res.output.replace("\n", "")


BAD_FLAGS = [
    ("formation", ["--patterns", "circle,hexagon"], "--patterns"), ("formation", ["--trials", "0"], "--trials"),
    ("formation", ["--methods", "magic"], "--methods"), ("healing", ["--methods", "magic"], "--methods"),
    ("planner", ["--configs", "swarm,warp"], "--configs"), ("planner", ["--repeats", "0"], "--repeats"),
    ("planner", ["--reference-agents", "0"], "--reference-agents"), ("formation", ["--device", "meta"], "--device"),
    ("sysu", ["--device", "tpu"], "--device"), ("collision", ["--threads", "0"], "--threads"),
    ("coverage", ["--patterns", "U,hexagon"], "--patterns"), ("coverage", ["--starts", "0"], "--starts"),
    ("coverage", ["--area-per-agent", "-1"], "--area-per-agent"),
    ("wallclock", ["--runs", "0"], "--runs"), ("wallclock", ["--latency-target-ms", "-5"], "--latency-target-ms"),
    ("wallclock", ["--mission", "tests/data/bad_missions/clock_start_timeout_negative.yaml"], "clock.start_timeout_s"),
]


@pytest.mark.parametrize(("bench", "args", "flag"), BAD_FLAGS)
def test_bad_flags_exit_2_naming_the_flag(monkeypatch, capsys, bench, args, flag):
    monkeypatch.setattr(sys, "argv", ["gs", "bench", bench, *args])
    with pytest.raises(SystemExit) as done:
        main()
    assert done.value.code == 2
    assert flag in capsys.readouterr().err
