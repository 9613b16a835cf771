"""`gs patterns list | show`: the library listing, PNG output, errors as messages with exit code 2."""

import subprocess
import sys

import matplotlib.image
from typer.testing import CliRunner

from groundstation.cli.main import app
from groundstation.patterns import LIBRARY_NAMES

runner = CliRunner()


def test_list_names_every_library_shape():
    result = runner.invoke(app, ["patterns", "list"])
    assert result.exit_code == 0, result.output
    for name in LIBRARY_NAMES:
        assert name in result.output


def test_show_writes_a_png(tmp_path):
    out = tmp_path / "a.png"
    result = runner.invoke(app, ["patterns", "show", "a", "--agents", "15", "--out", str(out)])
    assert result.exit_code == 0, result.output
    image = matplotlib.image.imread(out)
    assert image.shape[0] > 300 and image.shape[1] > 300
    assert image[..., :3].std() > 0.05  # not a blank canvas


def test_show_with_size_and_with_area(tmp_path):
    for option, value in (("--size", "3"), ("--area", "10")):
        out = tmp_path / f"star{option}.png"
        result = runner.invoke(app, ["patterns", "show", "Star", option, value, "--out", str(out)])
        assert result.exit_code == 0, result.output
        assert out.stat().st_size > 10_000


def test_bad_name_is_a_message_and_exit_code_2(tmp_path):
    proc = subprocess.run([sys.executable, "-m", "groundstation.cli.main", "patterns", "show", "hexagon",
                           "--out", str(tmp_path / "x.png")], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2
    assert "unknown shape 'hexagon'" in proc.stderr and "Traceback" not in proc.stderr
    assert not (tmp_path / "x.png").exists()
