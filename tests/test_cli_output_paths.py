"""Every option that names where output goes is checked before any work starts: a path that cannot be written is
exit 2 with a message naming the option and the path, never a traceback after the run (groundstation.output_paths)."""

from __future__ import annotations

import pytest

from groundstation.cli.main import main
from groundstation.output_paths import writable_dir, writable_file

MISSION = "mission_files/demo.yaml"

# each: the command line with {bad} where the unwritable path goes, and the option the message must name
COMMANDS = [
    (["launch", MISSION, "--headless", "--summary", "{bad}/s.json"], "--summary"),
    (["launch", MISSION, "--headless", "--log-dir", "{bad}/logs"], "--log-dir"),
    (["launch", MISSION, "--headless", "--record", "{bad}/run.rrd"], "--record"),
    (["sequencer", MISSION, "--summary", "{bad}/s.json"], "--summary"),
    (["dashboard", "--mission", MISSION, "--record", "{bad}/run.rrd"], "--record"),
    (["dashboard", "screenshot", "run.rrd", "--out", "{bad}/shot.png"], "--out"),
    (["patterns", "show", "A", "--out", "{bad}/a.png"], "--out"),
    (["patterns", "gallery", "--out-dir", "{bad}/gallery"], "--out-dir"),
    (["bench", "formation", "--trials", "1", "--out", "{bad}/results"], "--out"),
    (["bench", "healing", "--trials", "1", "--out", "{bad}/results"], "--out"),
    (["bench", "planner", "--out", "{bad}/results"], "--out"),
    (["bench", "collision", "--trials", "1", "--out", "{bad}/results"], "--out"),
    (["bench", "cvar", "--out", "{bad}/results"], "--out"),
    (["bench", "coverage", "--out", "{bad}/results"], "--out"),
    (["bench", "sysu", "--trials", "1", "--out", "{bad}/results"], "--out"),
    (["bench", "fixedwing", "--trials", "1", "--out", "{bad}/results"], "--out"),
    (["bench", "wallclock", "--runs", "1", "--out", "{bad}/results"], "--out"),
]


@pytest.mark.parametrize(("argv", "flag"), COMMANDS, ids=[" ".join(a[:2]) + " " + f for a, f in COMMANDS])
def test_an_output_path_that_cannot_be_written_is_refused_by_name(argv, flag, tmp_path, capsys):
    blocker = tmp_path / "a_file"
    blocker.write_text("not a folder\n")  # nothing can be made below a file, whoever runs the test
    with pytest.raises(SystemExit) as exit_:
        main([a.replace("{bad}", str(blocker)) for a in argv])
    err = capsys.readouterr().err
    assert exit_.value.code == 2, err
    assert f"{flag}:" in err and "cannot write" in err and str(blocker) in err and "Traceback" not in err
    assert blocker.read_text() == "not a folder\n"


def test_the_checks_leave_nothing_behind_and_keep_what_was_there(tmp_path):
    assert writable_dir(tmp_path / "a" / "b", "--out") == tmp_path / "a" / "b"
    assert writable_file(tmp_path / "c" / "run.rrd", "--record") == tmp_path / "c" / "run.rrd"
    assert not list(tmp_path.iterdir())  # the folders made to try were removed again
    kept = tmp_path / "old.rrd"
    kept.write_bytes(b"earlier run")
    assert writable_file(kept, "--record") == kept and kept.read_bytes() == b"earlier run"
