"""Settings files: TOML round trip, the hand-written serializer, and every error naming the file."""

from __future__ import annotations

import dataclasses
import math
import sys

import pytest

from obscurances.errors import SettingsError
from obscurances.settings import BANDS, BandSettings, SSOSettings
from obscurances.settings_io import dumps_toml, load_settings, save_settings

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib


def _tuned() -> SSOSettings:
    """Every kind of value away from its default: enums, floats, ints, bools, vectors, None."""
    return (
        SSOSettings(
            transfer="exp",
            estimator="hemisphere",
            combine="mean",
            bleeding=0.3,
            bias=1e-5,
            ambient=1.25,
            ambient_color=(0.9, 0.95, 1.0),
            direct=0.0,
            light_dir=(-0.2, 1.0, 0.1),
            background=(0.0, 0.0, 0.0),
            smooth_normals=True,
            seed=12345,
        )
        .replace_band("low", angle=33.3, dmax_abs=0.75, samples=7, weight=2.5)
        .replace_band("mid", enabled=False, radius=2.0, max_radius=0.05)
        .replace_band("high", min_radius_px=1.0, dmax=0.001)
    )


@pytest.mark.parametrize("settings", [SSOSettings(), _tuned()], ids=["defaults", "tuned"])
def test_round_trip(tmp_path, settings):
    path = save_settings(settings, tmp_path / "s.toml")
    assert path == tmp_path / "s.toml"
    assert load_settings(path) == settings
    with open(path, "rb") as f:  # a standard TOML reader sees the to_dict layout
        data = tomllib.load(f)
    expected = settings.to_dict()
    for band in BANDS:
        expected[band] = {k: v for k, v in expected[band].items() if v is not None}
    assert data == expected


def test_the_file_documents_every_key(tmp_path):
    text = save_settings(SSOSettings(), tmp_path / "s.toml").read_text()
    assert "[low]" in text and "[mid]" in text and "[high]" in text
    assert "# limit angle between S - P and P's normal" in text
    assert f"[degrees]; (0, 90]; default {SSOSettings().low.angle}" in text
    assert "one of sqrt, linear, exp, ao; default sqrt" in text
    assert "dmax_abs" not in text.replace("# reach d_max in world units", "")  # None: no key
    for f in dataclasses.fields(SSOSettings):
        if f.name not in BANDS:
            assert f"\n{f.name} = " in text, f.name
    for f in dataclasses.fields(BandSettings):
        if f.name != "dmax_abs":
            assert text.count(f"\n{f.name} = ") == 3, f.name


def test_partial_files_keep_defaults(tmp_path):
    path = tmp_path / "partial.toml"
    path.write_text('transfer = "ao"\n\n[high]\nsamples = 32\nangle = 70\n')
    s = load_settings(path)
    assert s == SSOSettings(transfer="ao").replace_band("high", samples=32, angle=70.0)
    assert isinstance(s.high.angle, float)
    empty = tmp_path / "empty.toml"
    empty.write_text("# nothing\n")
    assert load_settings(empty) == SSOSettings()


def test_dumps_toml_values():
    text = dumps_toml(
        {
            "s": 'quote " back \\ line\n é',
            "f": 1e-05,
            "g": 60.0,
            "i": 3,
            "b": False,
            "inf": math.inf,
            "arr": [1.5, 2, True],
            "none": None,
            "key with space": 1,
            "t": {"x": 0.1, "skip": None},
        },
        comments={"f": "a float", "t.x": "in a table"},
    )
    data = tomllib.loads(text)
    assert data == {
        "s": 'quote " back \\ line\n é',
        "f": 1e-05,
        "g": 60.0,
        "i": 3,
        "b": False,
        "inf": math.inf,
        "arr": [1.5, 2, True],
        "key with space": 1,
        "t": {"x": 0.1},
    }
    assert isinstance(data["g"], float) and isinstance(data["i"], int)
    assert "# a float\nf = " in text and "# in a table\nx = " in text
    with pytest.raises(TypeError, match="nested deeper"):
        dumps_toml({"t": {"u": {"v": 1}}})
    with pytest.raises(TypeError, match="cannot write"):
        dumps_toml({"o": object()})


@pytest.mark.parametrize(
    ("content", "message"),
    [
        ("transfer = ", "is not valid TOML"),
        ("colour = 1", "unknown setting 'colour'"),
        ("[low]\nreach = 1", "unknown band setting 'low.reach'"),
        ("low = 3", "'low' must be a table"),
        ('transfer = "cubic"', "unknown transfer 'cubic'"),
        ("transfer = 2", "'transfer' = 2 is not a string"),
        ('bleeding = "lots"', "'bleeding' = 'lots' is not a number"),
        ("smooth_normals = 1", "'smooth_normals' = 1 is not true or false"),
        ("[mid]\nsamples = 2.5", "'mid.samples' = 2.5 is not a whole number"),
        ('[mid]\nenabled = "no"', "'mid.enabled' = 'no' is not true or false"),
        ("ambient_color = [1, 1]", "'ambient_color' = [1, 1] is not an array of 3 numbers"),
        ("[low]\nangle = 95", "low.angle = 95 is outside (0, 90] degrees"),
        ("[high]\ndmax_abs = -1", "high.dmax_abs = -1 is outside (0, inf]"),
        ("light_dir = [0, 0, 0]", "light_dir must be a non-zero finite 3-vector"),
        (
            "[low]\nenabled = false\n[mid]\nenabled = false\n[high]\nenabled = false",
            "every band is disabled",
        ),
    ],
)
def test_bad_files_name_the_file_and_the_key(tmp_path, content, message):
    path = tmp_path / "bad.toml"
    path.write_text(content)
    with pytest.raises(SettingsError) as info:
        load_settings(path)
    text = str(info.value)
    assert f"settings file '{path}'" in text
    assert message in text, text


def test_unreadable_paths(tmp_path):
    with pytest.raises(SettingsError, match="does not exist"):
        load_settings(tmp_path / "missing.toml")
    with pytest.raises(SettingsError, match="is a directory"):
        load_settings(tmp_path)
    binary = tmp_path / "binary.toml"
    binary.write_bytes(b"\xff\xfe\x00")
    with pytest.raises(SettingsError, match=str(binary).replace("\\", "\\\\")):
        load_settings(binary)


def test_save_refuses_invalid_settings_and_unwritable_paths(tmp_path):
    with pytest.raises(SettingsError, match="--low-angle"):
        save_settings(SSOSettings().replace_band("low", angle=0.0), tmp_path / "x.toml")
    assert not (tmp_path / "x.toml").exists()
    blocker = tmp_path / "file"
    blocker.write_text("")
    with pytest.raises(SettingsError, match="cannot write settings file"):
        save_settings(SSOSettings(), blocker / "s.toml")
    nested = save_settings(SSOSettings(), tmp_path / "a" / "b" / "s.toml")
    assert nested.exists() and not list(nested.parent.glob(".*.tmp"))
