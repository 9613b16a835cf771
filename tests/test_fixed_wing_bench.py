"""The fixed-wing bench: a short flight of the mission's aircraft, limits asserted from the logged states; CLI output."""

import dataclasses
import json
import math

import pytest
import torch
from typer.testing import CliRunner

from groundstation.cli.main import app
from groundstation.experiments.fixed_wing import FlightLog, check_limits, fixed_wing_rows
from groundstation.experiments.mission_sim import fly_mission
from groundstation.mission import load_mission

MISSION = "mission_files/fixed_wing.yaml"


def _short_mission():
    """The mission's aircraft, planner and walls, but two short phases: a V, then a turn tighter than they can fly."""
    m = load_mission(MISSION)
    v = dataclasses.replace(m.phases[0], path=((0.0, 0.0), (20.0, 0.0)))
    # a 12 m radius at 9.8 m/s asks for 0.82 rad/s: the aircraft must saturate at 0.5 rad/s and fall outside
    arc = tuple((20.0 + 12.0 * math.sin(a / 6 * math.pi / 2), 12.0 - 12.0 * math.cos(a / 6 * math.pi / 2)) for a in range(7))
    turn = dataclasses.replace(m.phases[4], path=arc, speed=9.8)
    # a shorter horizon and no walls keep the test quick; the limits are the model's, whatever the planner does
    return dataclasses.replace(m, phases=(v, turn), planner={**m.planner, "horizon": 8}, obstacles=type(m.obstacles)())


@pytest.fixture(scope="module")
def flight():
    return fly_mission(_short_mission(), trials=1, samples=32, seed=0, process_noise_std=0.3)


def test_every_step_of_every_aircraft_keeps_the_stall_and_turn_limits(flight):
    log = FlightLog.of(flight)
    assert log.speed.shape == (flight.schedule.steps, 1, 8)
    speed, turn = log.speed[log.living], log.turn[log.living]
    assert float(speed.min()) >= 1.5 - 1e-4 and float(turn.max()) <= 0.5 + 1e-4
    assert float(turn.max()) > 0.45  # the tight turn does push them to the limit
    check_limits(log, flight.cfg.dynamics)
    # ground speed in the logged positions agrees with the logged states
    hop = (flight.result.positions[1:] - flight.result.positions[:-1]).norm(dim=-1).double() / flight.cfg.dt
    torch.testing.assert_close(hop[log.living], speed, atol=2e-3, rtol=1e-4)


def test_check_limits_names_the_aircraft_that_broke_one(flight):
    log = FlightLog.of(flight)
    slow = dataclasses.replace(log, speed=log.speed.clone().index_put_((torch.tensor(3), torch.tensor(0), torch.tensor(5)), torch.tensor(1.2, dtype=torch.float64)))
    with pytest.raises(AssertionError, match="trial 0 agent 5 flew at 1.2000 m/s at step 3"):
        check_limits(slow, flight.cfg.dynamics)


def test_rows_report_spacing_collisions_and_limits_per_phase_and_overall(flight):
    rows = fixed_wing_rows(flight, FlightLog.of(flight))
    assert [r["phase"] for r in rows] == ["V formation", "U-turn", "all"]
    total = rows[-1]
    assert total["collisions"] == 0 and total["min_spacing_m"] > 1.0
    assert total["min_spacing_m"] <= total["mean_spacing_m"] < 20.0
    assert total["min_speed_mps"] >= 1.5 - 1e-4 and total["max_turn_rate_radps"] <= 0.5 + 1e-4
    for key in ("near_misses", "inside_ratio", "formation_score", "mean_speed_mps"):
        assert key in total


def test_gs_bench_fixedwing_writes_the_results_files(tmp_path):
    mission = tmp_path / "fw.yaml"
    text = open(MISSION).read()
    # the same aircraft, one short phase (the file's schema, not a copy of the code path)
    head, _, _ = text.replace("horizon: 20", "horizon: 8").partition("\nphases:\n")
    mission.write_text(head + "\nphases:\n  - {name: V formation, pattern: {name: V, rotation: 90}, path: [[0.0, 0.0], [6.0, 0.0]], "
                       "speed: 9.8, trigger: {type: waypoint}}\n")
    result = CliRunner().invoke(app, ["bench", "fixedwing", "--mission", str(mission), "--trials", "1", "--samples", "32",
                                      "--no-plots", "--out", str(tmp_path / "out")])
    assert result.exit_code == 0, result.output
    data = json.loads((tmp_path / "out" / "fixedwing.json").read_text())
    assert data["experiment"] == "fixedwing" and data["limits_checked"] is True and data["phase_gains"] == {}
    assert {"min_spacing_m", "mean_spacing_m", "collisions", "min_speed_mps", "max_turn_rate_radps"} <= set(data["rows"][-1])
    assert data["paper"][0]["mean_spacing_m"] == 6.90 and data["paper"][0]["min_spacing_m"] == 1.40
    assert "6.90" in (tmp_path / "out" / "fixedwing.md").read_text()
