"""`gs bench pool`: runs of Experiments 3 and 4 at other seeds pooled into one table of all their trials."""

import json
import sys

import pytest
import torch

from groundstation.cli.main import main
from groundstation.experiments.pooling import pool_rows

CVAR = ["bench", "cvar", "--alphas", "0.5", "--obstacles", "15", "--steps", "4", "--samples", "16",
        "--cvar-samples", "4", "--trials", "2", "--no-plots"]
# a results file's protocol as CollisionProtocol.describe writes it (what the tables' text reads)
PROTOCOL = {"agents": 30, "trials": 10, "steps": 350, "samples": 256, "horizon": 15, "dt": 0.1, "seed": 0,
            "cvar_samples": 32, "goal_x_m": 56.0, "measurement_std_m": 0.1, "agent_radius_m": 0.2, "device": "cpu",
            "threads": 1, "alpha": 0.9}


def _summary(values: torch.Tensor) -> dict:
    """A cell's row as collision_metrics writes it, from per-trial values (population std, as there)."""
    return {"scenario": "dynamic", "method": "cvar", "trials": values.numel(),
            "survival_mean": float(values.mean()), "survival_std": float(values.std(unbiased=False)),
            "margin_m": float(values.mean() + 1), "utilisation": 0.5, "energy_j": float(values.sum()),
            "path_m": 50.0, "collisions_per_trial": 0.0, "min_separation_m": float(values.min())}


def test_pooled_row_is_the_row_of_all_the_trials():
    survival = torch.rand(17, generator=torch.Generator().manual_seed(3), dtype=torch.float64)
    parts = [survival[:5], survival[5:7], survival[7:]]
    pooled = pool_rows([_summary(p) for p in parts])
    whole = _summary(survival)
    assert pooled["trials"] == 17
    for key in ("survival_mean", "survival_std", "margin_m", "min_separation_m"):
        assert pooled[key] == pytest.approx(whole[key], abs=1e-12), key
    # energy_j: a mean over trials in the results; each part's mean weighted by its trials
    assert pooled["energy_j"] == pytest.approx(sum(float(p.sum()) * p.numel() for p in parts) / 17)


def test_pooled_separation_ignores_the_runs_where_nobody_met():
    met, apart = torch.tensor([0.9, 1.0], dtype=torch.float64), torch.tensor([0.8], dtype=torch.float64)
    rows = [_summary(met), {**_summary(apart), "min_separation_m": None}]
    assert pool_rows(rows)["min_separation_m"] == 0.9
    assert pool_rows([{**rows[0], "min_separation_m": None}, rows[1]])["min_separation_m"] is None


def _gs(monkeypatch, args):
    monkeypatch.setattr(sys, "argv", ["gs", *args])
    with pytest.raises(SystemExit) as done:
        main()
    return done.value.code


def test_two_cvar_runs_at_other_seeds_pool_into_one_table(tmp_path, monkeypatch, capsys):
    for seed in (0, 2):
        assert _gs(monkeypatch, [*CVAR, "--seed", str(seed), "--out", str(tmp_path / f"s{seed}")]) in (0, None)
    runs = [json.loads((tmp_path / f"s{seed}" / "cvar.json").read_text()) for seed in (0, 2)]
    out = tmp_path / "pooled"
    args = ["bench", "pool", str(tmp_path / "s2" / "cvar.json"), str(tmp_path / "s0" / "cvar.json"), "--out", str(out),
            "--no-plots"]
    assert _gs(monkeypatch, args) in (0, None)
    pooled = json.loads((out / "cvar.json").read_text())
    assert pooled["experiment"] == "cvar" and pooled["command"] == "gs " + " ".join(args)
    assert pooled["protocol"]["trials"] == 4 and pooled["protocol"]["seed"] == 0
    assert [(r["seed"], r["trials"]) for r in pooled["pooled_from"]] == [(0, 2), (2, 2)]
    (row,) = pooled["rows"]
    assert row["trials"] == 4
    assert row["energy_j"] == pytest.approx((runs[0]["rows"][0]["energy_j"] + runs[1]["rows"][0]["energy_j"]) / 2)
    assert pooled["alpha_table"][0]["energy_j"] == pytest.approx(row["energy_j"])
    md = (out / "cvar.md").read_text()
    assert "4 trials per cell" in md and "trials 0..1:" in md and "trials 2..3:" in md


@pytest.mark.parametrize(("second", "named"), [
    (["--seed", "1"], "protocol.seed"),  # trials 1..2 overlap trials 0..1
    (["--seed", "2", "--samples", "8"], "protocol.samples"),
    (["--seed", "2", "--alphas", "0.7"], "protocol.alphas"),
])
def test_runs_that_cannot_be_pooled_exit_2_naming_why(tmp_path, monkeypatch, capsys, second, named):
    assert _gs(monkeypatch, [*CVAR, "--out", str(tmp_path / "a")]) in (0, None)
    assert _gs(monkeypatch, [*CVAR, *second, "--out", str(tmp_path / "b")]) in (0, None)
    capsys.readouterr()
    code = _gs(monkeypatch, ["bench", "pool", str(tmp_path / "a" / "cvar.json"), str(tmp_path / "b" / "cvar.json"),
                             "--out", str(tmp_path / "out")])
    err = " ".join(capsys.readouterr().err.split())
    assert code == 2 and named in err and "Traceback" not in err
    assert not (tmp_path / "out").exists()


def test_files_that_are_not_results_exit_2(tmp_path, monkeypatch, capsys):
    (tmp_path / "bad.json").write_text("{not json")
    (tmp_path / "formation.json").write_text(json.dumps({"experiment": "formation"}))
    cell = {**_summary(torch.tensor([1.0, 0.9], dtype=torch.float64)), "alpha": 0.5, "dynamic_obstacles": 15}
    results = {"experiment": "cvar", "command": "gs bench cvar", "planner": {}, "protocol": {**PROTOCOL, "trials": 2}}
    edited = {"no_energy.json": {**results, "rows": [{k: v for k, v in cell.items() if k != "energy_j"}]},
              "text_margin.json": {**results, "rows": [{**cell, "margin_m": "wide"}]},
              "other_trials.json": {**results, "rows": [{**cell, "trials": 3}]},
              "no_alpha.json": {**results, "rows": [{k: v for k, v in cell.items() if k != "alpha"}]},
              "listed_alpha.json": {**results, "rows": [{**cell, "alpha": [0.5]}]},
              "twice.json": {**results, "rows": [cell, cell]},
              "text_planner.json": {**results, "planner": "grf-mppi", "rows": [cell]}}
    for name, payload in edited.items():
        (tmp_path / name).write_text(json.dumps(payload))
    for paths, named in ([tmp_path / "missing.json"] * 2, "cannot read"), ([tmp_path / "bad.json"] * 2, "not JSON"), \
            ([tmp_path / "formation.json"] * 2, "'formation'"), \
            ([tmp_path / "no_energy.json"] * 2, "rows[0].energy_j"), \
            ([tmp_path / "text_margin.json"] * 2, "rows[0].margin_m: expected a number, found 'wide'"), \
            ([tmp_path / "other_trials.json"] * 2, "rows[0].trials: expected the protocol's 2, found 3"), \
            ([tmp_path / "no_alpha.json"] * 2, "rows[0].alpha: missing"), \
            ([tmp_path / "listed_alpha.json"] * 2, "rows[0].alpha: expected a number, found [0.5]"), \
            ([tmp_path / "twice.json"] * 2, "rows[1]: the cell (0.5, 15) appears twice"), \
            ([tmp_path / "text_planner.json"] * 2, "planner: expected a mapping"):
        assert _gs(monkeypatch, ["bench", "pool", *map(str, paths)]) == 2
        err = " ".join(capsys.readouterr().err.split())  # rich wraps the message at the terminal's width
        assert named in err and "Traceback" not in err


def _collision_run(seed: int, **edits) -> dict:
    """A results file of gs bench collision, as the bench writes it, flown at `seed`; `edits` replace its fields."""
    cell = {**_summary(torch.tensor([1.0, 0.9] * 5, dtype=torch.float64)), "scenario": "mixed", "alpha": 0.9}
    planner = {"samples": 256, "horizon": 15, "seed": seed, "collision": {"potential": "cvar", "alpha": 0.9}}
    return {"experiment": "collision", "command": f"gs bench collision --seed {seed} --trials 10",
            "protocol": {**PROTOCOL, "seed": seed}, "planner": {"cvar": planner}, "rows": [cell],
            "paper": [], "wall_time_s": 100.0, **edits}


def _with_protocol(at: int, **fields) -> dict:
    """_collision_run(at) with its protocol's `fields` replaced (None: left out), its rows' trials the protocol's."""
    run = _collision_run(at)
    protocol = {k: v for k, v in {**run["protocol"], **fields}.items() if v is not None}
    rows = [{**r, "trials": protocol["trials"]} for r in run["rows"]] if "trials" in fields else run["rows"]
    return {**run, "protocol": protocol, "rows": rows}


def test_hand_made_collision_runs_pool(tmp_path, monkeypatch, capsys):
    """The fields the next test breaks one at a time: unbroken, they pool."""
    for seed in (0, 10):
        (tmp_path / f"s{seed}.json").write_text(json.dumps(_collision_run(seed)))
    args = ["bench", "pool", str(tmp_path / "s0.json"), str(tmp_path / "s10.json"), "--out", str(tmp_path / "out")]
    assert _gs(monkeypatch, args) in (0, None)
    pooled = json.loads((tmp_path / "out" / "collision.json").read_text())
    assert pooled["protocol"]["trials"] == 20 and pooled["wall_time_s"] == 200.0


# each found by a fuzz audit (the comment: what it ended in before read_results checked it): the first file, the
# second, and the file and field the error must name
BAD_RUNS = {
    "binary": (b"\xff\xfe\x00", _collision_run(10), "bad.json is not JSON: not UTF-8 text"),  # UnicodeDecodeError
    "nested": (b"[" * 100_000, _collision_run(10),  # RecursionError
               "bad.json is not a results file: nested too deeply"),
    "no_trials": (_with_protocol(0, trials=0), _with_protocol(1000, trials=0),  # ZeroDivisionError
                  "bad.json: protocol.trials: expected a positive whole number, found 0"),
    "negative_trials": (_with_protocol(0, trials=-3), _collision_run(10),  # pooled into a wrong table, exit 0
                        "bad.json: protocol.trials: expected a positive whole number, found -3"),
    # an AttributeError
    "planner_number": (_collision_run(0, planner={"cvar": 1}), _collision_run(10, planner={"cvar": 1}),
                       "bad.json: planner.cvar: expected a mapping, found 1"),
    "wall_time_text": (_collision_run(10, wall_time_s="abc"), _collision_run(0),  # TypeError
                       "bad.json: wall_time_s: expected seconds"),
    "no_agents": (_with_protocol(0, agents=None), _with_protocol(10, agents=None),  # KeyError
                  "bad.json: protocol.agents: expected a positive whole number, missing"),
    "boolean_seed": (_with_protocol(0, seed=True), _collision_run(10),
                     "bad.json: protocol.seed: expected a whole number >= 0, found True"),
    "listed_experiment": (_collision_run(0, experiment=["collision"]), _collision_run(10),  # TypeError: unhashable
                          "bad.json: expected the results of collision or cvar"),
    "numbered_scenario": (_collision_run(0, rows=[{**_collision_run(0)["rows"][0], "scenario": 5}]),  # TypeError
                          _collision_run(10), "bad.json: rows[0].scenario: expected a name, found 5"),
    "huge_margin": (_collision_run(0, rows=[{**_collision_run(0)["rows"][0], "margin_m": 10**400}]),  # OverflowError
                    _collision_run(10), "bad.json: rows[0].margin_m: expected a number"),
    "command_number": (_collision_run(0, command=7), _collision_run(10), "bad.json: command: expected"),
}


@pytest.mark.parametrize("case", BAD_RUNS)
def test_bad_results_files_exit_2_naming_the_file_and_field(tmp_path, monkeypatch, capsys, case):
    bad, good, named = BAD_RUNS[case]
    for name, run in (("bad.json", bad), ("good.json", good)):
        (tmp_path / name).write_bytes(run if isinstance(run, bytes) else json.dumps(run).encode())
    monkeypatch.setenv("COLUMNS", "1000")  # one line: rich would wrap the file's path at the terminal's width
    capsys.readouterr()
    code = _gs(monkeypatch, ["bench", "pool", str(tmp_path / "bad.json"), str(tmp_path / "good.json"),
                             "--out", str(tmp_path / "out"), "--no-plots"])
    err = capsys.readouterr().err
    assert code == 2, err
    assert named in err and "Traceback" not in err
    assert len(err.strip().splitlines()) == 1
    assert not (tmp_path / "out").exists()
