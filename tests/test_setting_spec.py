"""One description of a setting (settings.fields.SettingSpec): a setting declared once is found
by the flags, the TOML reader and writer, the validation and the panel, and each band shows the
knobs of the method drawing it."""

from __future__ import annotations

import argparse
import dataclasses
from dataclasses import dataclass

import pytest

from obscurances.cli.args import Parser, add_settings_arguments, settings_from_args
from obscurances.errors import SettingsError
from obscurances.settings import BANDS, BandSettings, Estimator, LowSource, SSOSettings
from obscurances.settings.fields import Kind, Widget, setting, specs
from obscurances.settings.options import knobs
from obscurances.settings_io import load_settings, save_settings
from obscurances.viewer.panel import panel_rows, setting_flag


@dataclass(frozen=True)
class _GlowBand(BandSettings):
    """A band with one more knob, read by the horizon estimator alone."""

    glow_steps: int = setting(
        3, "a test knob", unit="steps", lo=1, hi=9, applies=(Estimator.HORIZON,)
    )


_GLOW = {b: _GlowBand(**dataclasses.asdict(getattr(SSOSettings(), b))) for b in BANDS}


@dataclass(frozen=True)
class _Glow(SSOSettings):
    """The settings with one more method setting and bands of :class:`_GlowBand`."""

    low: BandSettings = _GLOW["low"]
    mid: BandSettings = _GLOW["mid"]
    high: BandSettings = _GLOW["high"]
    glow: float = setting(0.25, "a test setting", unit="x test", lo=0.0, hi=2.0)


def _parse(*argv: str) -> tuple[argparse.ArgumentParser, argparse.Namespace]:
    parser = Parser(prog="test")
    add_settings_arguments(parser, _Glow)
    parser.add_argument("--settings")
    return parser, parser.parse_args(list(argv))


def test_a_new_setting_has_its_flag_toml_key_and_widget(tmp_path):
    """Declared once in a subclass: its flag, its --help line, its TOML key and comment, its
    range check and its panel row come from that declaration alone."""
    parser, args = _parse("--glow", "1.5", "--mid-glow-steps", "7")
    s = settings_from_args(args, base=_Glow())
    assert s.glow == 1.5 and s.mid.glow_steps == 7 and s.low.glow_steps == 3
    help_text = " ".join(parser.format_help().split())
    assert "--glow X a test setting [x test]; [0, 2]; default 0.25" in help_text
    assert "--high-glow-steps N a test knob [steps]; [1, 9]; default 3" in help_text

    path = save_settings(s, tmp_path / "glow.toml")
    text = path.read_text()
    assert "# a test setting [x test]; [0, 2]; default 0.25\nglow = 1.5\n" in text
    assert "\nglow_steps = 7\n" in text
    assert load_settings(path, _Glow()) == s
    (tmp_path / "bad.toml").write_text("glow = 3.0\n")
    with pytest.raises(SettingsError, match=r"glow = 3 is outside \[0, 2\] x test"):
        load_settings(tmp_path / "bad.toml", _Glow())
    (tmp_path / "kind.toml").write_text("[low]\nglow_steps = 2.5\n")
    with pytest.raises(SettingsError, match=r"'low\.glow_steps' = 2\.5 is not a whole number"):
        load_settings(tmp_path / "kind.toml", _Glow())
    with pytest.raises(SettingsError, match="--low-glow-steps 10 is not a whole number in"):
        _Glow().replace_band("low", glow_steps=10).validate()

    rows = dict(panel_rows(s))
    assert rows["glow"].widget is Widget.LOG_SLIDER and rows["glow"].hi == 2.0  # down to 0: log
    band_rows = dict(panel_rows(s.replace(low_source="screen"), "mid"))
    assert band_rows["glow steps"].widget is Widget.SLIDER
    assert setting_flag(band_rows["glow steps"], "mid") == "--mid-glow-steps"
    paper = dict(panel_rows(s.replace(estimator="paper"), "mid"))
    assert "glow steps" not in paper  # read by the horizon estimator alone


def test_each_band_shows_the_knobs_of_the_method_drawing_it():
    horizon = SSOSettings(estimator="horizon", low_source="screen")
    paper = horizon.replace(estimator="paper")
    names = {s: {k.name for k in knobs(s, "mid")} for s in (horizon, paper)}
    assert {"slices", "steps"} <= names[horizon] and "samples" not in names[horizon]
    assert "samples" in names[paper] and not {"slices", "steps"} & names[paper]
    voxel_low = {k.name for k in knobs(horizon.replace(low_source=LowSource.VOXELS), "low")}
    assert "samples" in voxel_low and not {"slices", "steps", "radius"} & voxel_low
    # thickness only where some band runs the horizon estimator; the voxel grid's size only
    # where the low band is the voxel tracer
    assert "thickness" in {k.name for k in knobs(horizon)}
    assert "thickness" not in {k.name for k in knobs(paper)}
    assert "voxel_resolution" not in {k.name for k in knobs(horizon)}
    voxels = horizon.replace(low_source=LowSource.VOXELS)
    assert "voxel_resolution" in {k.name for k in knobs(voxels)}
    assert "voxel_resolution" not in {
        k.name for k in knobs(voxels.replace_band("low", enabled=False))
    }


def test_every_count_is_bounded_from_its_declaration():
    """No count is checked by hand: each declares its range, and values past either end or not
    whole are refused with the setting's flag."""
    for obj, prefix in [(SSOSettings(), ""), (SSOSettings().low, "low")]:
        for spec in specs(obj):
            if spec.kind is not Kind.COUNT:
                continue
            assert spec.lo is not None and spec.hi is not None, spec.name
            too_big = int(spec.hi) + (0 if spec.hi_open else 1)
            for bad in (int(spec.lo) - 1, too_big, 1.5, True):
                s = (
                    SSOSettings().replace_band("low", **{spec.name: bad})
                    if prefix
                    else SSOSettings().replace(**{spec.name: bad})
                )
                with pytest.raises(SettingsError, match="is not a whole number"):
                    s.validate()


def test_the_flags_of_the_off_switches():
    _, args = _parse("--no-mid", "--no-bleeding", "--no-direct", "--no-temporal")
    s = settings_from_args(args, base=_Glow())
    assert not s.mid.enabled and s.low.enabled
    assert s.bleeding == 0.0 and s.direct == 0.0 and s.temporal is False
    assert "--mid-enabled" not in _parse()[0].format_help()


@pytest.mark.parametrize(
    ("argv", "shown", "hidden"),
    [
        (("--help",), "--mid-slices", "--mid-samples"),  # the default estimator: horizon
        (("--estimator", "paper", "--help"), "--mid-samples", "--mid-slices"),
        (("--estimator=hemisphere", "--help"), "--mid-samples", "--thickness"),
        (("--preset", "paper", "--help"), "--mid-samples", "--mid-steps"),
        (("--help", "--estimator", "nonsense"), "--mid-slices", "--mid-samples"),  # never fails
    ],
)
def test_help_lists_the_knobs_of_the_estimator_in_use(capsys, argv, shown, hidden):
    parser = Parser(prog="test")
    add_settings_arguments(parser)
    with pytest.raises(SystemExit):
        parser.parse_args(list(argv))
    out = capsys.readouterr().out
    assert shown in out and hidden not in out
    # every flag is still accepted, shown or not
    assert parser.parse_args([hidden, "2"] if hidden != "--thickness" else [hidden, "0.5"])
