"""`gs bench sysu` on a tiny mission: phases from the file, one row per phase in the results format."""

import json

import pytest
from typer.testing import CliRunner

from groundstation.cli.main import app

TINY = """
name: tiny_sysu
arena: {bounds: [0.0, -5.0, 30.0, 5.0]}
robots:
  cf1: {uri: radio://0/80/2M/E7E7E7E701, initial_position: [4.0, -0.6, 0.0]}
  cf2: {uri: radio://0/80/2M/E7E7E7E702, initial_position: [4.0, 0.6, 0.0]}
  cf3: {uri: radio://0/80/2M/E7E7E7E703, initial_position: [5.0, -0.6, 0.0]}
  cf4: {uri: radio://0/80/2M/E7E7E7E704, initial_position: [5.0, 0.6, 0.0]}
  cf5: {uri: radio://0/80/2M/E7E7E7E705, initial_position: [6.0, -0.6, 0.0]}
  cf6: {uri: radio://0/80/2M/E7E7E7E706, initial_position: [6.0, 0.6, 0.0]}
planner:
  horizon: 8
  energies: [boundary, attraction, control_effort, velocity]
  velocity: {weight: 2.0}
  collision: {potential: cvar, alpha: 0.9, samples: 8, margin: 0.15}
prediction:
  neighbours: {acceleration_std: 0.3}
phases:
  - {name: S1, pattern: S, path: [[5.0, 0.0], [6.0, 0.0]], speed: 1.0, trigger: {type: waypoint}}
  - {name: Y, pattern: Y, path: [[6.0, 0.0], [6.5, 0.5]], speed: 1.0, trigger: {type: waypoint},
     planner: {velocity: {weight: 3.0}}}
obstacles:
  static: [{centre: [9.0, 3.0], radius: 0.3}]
"""


def test_gs_bench_sysu_writes_one_row_per_phase_with_pattern_and_coverage(tmp_path):
    mission = tmp_path / "tiny.yaml"
    mission.write_text(TINY)
    out = tmp_path / "out"
    result = CliRunner().invoke(app, ["bench", "sysu", "--mission", str(mission), "--trials", "2", "--samples", "32",
                                      "--final-steps", "3", "--no-plots", "--out", str(out)])
    assert result.exit_code == 0, result.output
    data = json.loads((out / "sysu.json").read_text())
    assert data["experiment"] == "sysu" and data["protocol"]["trials"] == 2
    assert data["protocol"]["neighbour_prediction"]["acceleration_std"] == 0.3  # the mission's, as workers read it
    rows = data["rows"]
    assert [(r["phase"], r["pattern"]) for r in rows] == [("S1", "S"), ("Y", "Y")]
    # the phases end where their centres reach the waypoints: 1 m and 0.71 m at 1 m/s
    assert [(r["first_step"], r["last_step"]) for r in rows] == [(0, 10), (11, 18)]
    for r in rows:
        assert 0.0 <= r["coverage_mean"] <= 1.0 and r["trials"] == 2 and "coverage_phase_mean" in r
        assert len(r["coverage_trials"]) == 2 and sum(r["coverage_trials"]) / 2 == pytest.approx(r["coverage_mean"])
    assert data["summary"]["obstacles"] == 1 and 0.0 <= data["summary"]["survival_mean"] <= 1.0
    assert [p["coverage_mean"] for p in data["paper"][:4]] == [0.986, 0.970, 0.969, 0.998]
    assert data["phase_gains"] == {"Y": {"velocity": {"weight": 3.0}}}  # the Y's own gains, as the file gives them
    markdown = (out / "sysu.md").read_text()
    assert "98.6" in markdown and "Phase Y: velocity weight 3.0." in markdown


def test_gs_bench_sysu_refuses_a_trigger_that_depends_on_the_swarm(tmp_path):
    mission = tmp_path / "converged.yaml"
    mission.write_text(TINY.replace("trigger: {type: waypoint}}\n  - {name: Y", "trigger: {type: converged}}\n  - {name: Y"))
    result = CliRunner().invoke(app, ["bench", "sysu", "--mission", str(mission), "--no-plots", "--out", str(tmp_path)])
    assert result.exit_code != 0
    assert "phases[0].trigger.type" in str(result.exception) + result.output
