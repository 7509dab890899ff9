"""What the command line says to a newcomer: help texts, messages and output formats (issue 15).

Every command runs for real (a subprocess; a pseudo-terminal where the output depends on one).
"""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

from obscurances.cli.main import COMMANDS

from .conftest import on_terminal


def _cli(*args: str, timeout: float = 300) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "obscurances", *args],
        capture_output=True,
        text=True,
        timeout=timeout,
    )


@pytest.mark.parametrize("command", sorted(COMMANDS))
def test_help_never_says_default_default_or_none(command):
    r = _cli(command, "--help")
    assert r.returncode == 0
    text = " ".join(r.stdout.split())
    assert "default default" not in text and "default None" not in text


def test_temporal_help_does_not_contradict_itself():
    text = " ".join(_cli("render", "--help").stdout.split())
    start = text.index("--temporal, --no-temporal")
    entry = text[start : text.index("--temporal-frames", start)]
    assert "on by default for sequences" in entry
    assert "default off" not in entry


def test_zero_up_vector_is_named_as_such(tmp_path):
    r = _cli("render", "wall", "--size", "32x24", "--up", "0,0,0", "--out", str(tmp_path / "o"))
    assert r.returncode == 2
    assert "--up is the zero vector" in r.stderr and "parallel" not in r.stderr
    assert not (tmp_path / "o").exists()


def test_animate_says_how_much_of_the_loop_it_rendered(tmp_path):
    r = _cli(
        "animate", "wall", "--size", "32x24", "--frames", "24", "--out", str(tmp_path / "a.gif")
    )
    assert r.returncode == 0, r.stderr
    assert "0.10 of its 8 s loop = 240 frames" in r.stdout
    help_text = " ".join(_cli("animate", "--help").stdout.split())
    assert "whose loop is 8 s, 240 frames at 30 fps" in help_text


@pytest.fixture(scope="module")
def two_frames(tmp_path_factory):
    root = tmp_path_factory.mktemp("cmp")
    for name, extra in (("a", []), ("b", ["--no-bleeding"])):
        r = _cli("render", "wall", "--size", "48x36", *extra, "--out", str(root / name))
        assert r.returncode == 0, r.stderr
    return root / "a" / "maps.npz", root / "b" / "maps.npz"


def test_compare_prints_a_table_on_a_terminal_and_json_in_a_pipe(two_frames):
    a, b = (str(p) for p in two_frames)
    table = on_terminal("compare", a, b)
    lines = table.strip().splitlines()
    assert lines[0].split() == ["map", "MAE", "RMSE", "PSNR", "dB", "SSIM", "bias"]
    rows = {line.split()[0]: line.split()[1:] for line in lines[1:-1]}
    assert set(rows) == {"low", "mid", "high", "obscurance", "obscurance_rgb"}
    assert rows["obscurance"][2] == "inf"  # bleeding changes the colour map only
    piped = json.loads(_cli("compare", a, b).stdout)
    bias = piped["obscurance_rgb"]["bias"]
    assert rows["obscurance_rgb"][4] == f"{bias:+.4f}"
    assert json.loads(on_terminal("compare", a, b, "--json"))["a"] == a
    assert "bias > 0: A brighter than B" in lines[-1]


def test_compare_help_defines_the_sign_of_bias():
    text = " ".join(_cli("compare", "--help").stdout.split())
    assert "bias = mean(A - B) is positive where A is brighter" in text
