"""--seed of every bench, of `gs sim` and of `gs radio`: a whole number in 0..2**32 - 1, refused otherwise by typer when the command
line is read (exit code 2, naming --seed), before any work starts. A fuzz audit found 99999999999999999999 ending in
torch's "Overflow when unpacking long long", -1 in numpy's ValueError (gs sim), and -1 taken by gs bench coverage
where gs bench collision refused it."""

import pytest
from typer.testing import CliRunner

from groundstation.cli.main import app
from groundstation.limits import SEED_MAX

runner = CliRunner()

COMMANDS = [["bench", name] for name in ("coverage", "collision", "cvar", "formation", "healing", "sysu", "fixedwing")]
COMMANDS += [["sim", "mission_files/demo.yaml"], ["radio", "mission_files/demo.yaml"]]


@pytest.mark.parametrize("seed", ["99999999999999999999", str(SEED_MAX + 1), "-1"])
@pytest.mark.parametrize("command", COMMANDS, ids=" ".join)
def test_a_seed_out_of_range_exits_2_naming_seed(tmp_path, command, seed):
    out = [] if command[0] in ("sim", "radio") else ["--out", str(tmp_path / "out")]
    result = runner.invoke(app, [*command, "--seed", seed, *out])
    assert result.exit_code == 2, result.output
    assert "Invalid value for '--seed'" in result.output and "Traceback" not in result.output
    assert not (tmp_path / "out").exists()


def test_every_seed_consumer_takes_the_range_ends():
    """What the bound stands for: numpy's and torch's generators take 0 and SEED_MAX, and the derived seeds the
    benches draw from (seed + trial, seed + 7919)."""
    import numpy as np
    import torch

    for seed in (0, SEED_MAX, SEED_MAX + 7919 + 10**6):
        np.random.default_rng(seed)
        torch.Generator().manual_seed(seed)
