"""`gs patterns list | show`: the library listing, PNG output, errors as messages with exit code 2."""

import subprocess
import sys

import matplotlib.image
import pytest
from typer.testing import CliRunner

from groundstation.cli.main import app, main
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


@pytest.mark.parametrize(("spacing", "named"), [
    ("nan", "expected a positive number, found nan"),  # passed `spacing <= 0`: ValueError from the lattice
    ("inf", "expected a positive number, found inf"),  # drew a PNG of an empty lattice
    ("0.0001", "expected at least 0.00068 m"),  # 2.3e9 lattice points: the lattice's ValueError
    ("1e300", "expected at most the pattern's extent"),  # OverflowError squaring it for the area
])
def test_a_spacing_the_lattice_cannot_take_exits_2_naming_spacing(tmp_path, monkeypatch, capsys, spacing, named):
    out = tmp_path / "c.png"
    monkeypatch.setattr(sys, "argv", ["gs", "patterns", "show", "circle", "--spacing", spacing, "--out", str(out)])
    monkeypatch.setenv("COLUMNS", "1000")  # one line: rich would wrap the message at the terminal's width
    with pytest.raises(SystemExit) as done:
        main()
    err = capsys.readouterr().err
    assert done.value.code == 2, err
    assert "--spacing" in err and named in err and "Traceback" not in err
    assert not out.exists()


def test_the_finest_spacing_is_the_lattices_own_bound():
    """What --spacing refuses is what lattice_points would: more than MAX_LATTICE_POINTS over the pattern's box."""
    from groundstation.cli.patterns_cmd import _check_spacing
    from groundstation.errors import InputError
    from groundstation.patterns import build_pattern
    from groundstation.patterns.lattice import MAX_LATTICE_POINTS, _index_range

    pattern = build_pattern({"name": "circle"}, agents=30)
    xmin, ymin, xmax, ymax = pattern.bounds
    for spacing in (0.00068, 0.05, 4.7):  # the finest the message offers, the default, one point across
        _check_spacing(spacing, pattern)
        (i0, i1), (j0, j1) = _index_range(xmin, xmax, spacing), _index_range(ymin, ymax, spacing)
        assert (i1 - i0 + 1) * (j1 - j0 + 1) <= MAX_LATTICE_POINTS
    with pytest.raises(InputError, match="expected at least 0.00068 m"):
        _check_spacing(0.00067, pattern)
