"""Named presets: ``paper`` restores the paper's whole method (issue 11: one flag away)."""

from __future__ import annotations

import numpy as np
import pytest

from obscurances.builtin import make
from obscurances.errors import SettingsError
from obscurances.settings import BANDS, SSOSettings

from .test_passes import _render
from .test_viewer import display  # noqa: F401  (the viewer tests' Xvfb fixture)

# The paper's settings as the package rendered them before the horizon estimator became the
# default (commit f9b8da4's defaults), with every band at full size and unfiltered: what
# ``--preset paper`` must reproduce bit for bit.
PAPER_BEFORE = {
    "estimator": "paper",
    "pattern": "tile",
    "temporal": False,
    "transfer": "sqrt",
    "combine": "product",
    "bias": 0.002,
    "bleeding": 1.0,
    "normalize_bleeding": True,
    "low_source": "screen",  # f9b8da4 had no other low band (the default is now auto)
    "low": {"angle": 40.0, "dmax": 0.25, "max_radius": 0.4, "samples": 12},
    "mid": {"angle": 70.0, "dmax": 0.08, "max_radius": 0.2, "samples": 8},
    "high": {"angle": 65.0, "dmax": 0.02, "max_radius": 0.1, "samples": 12},
}


def _paper_before() -> SSOSettings:
    data = {k: v for k, v in PAPER_BEFORE.items() if k not in BANDS}
    s = SSOSettings(**data)
    for b in BANDS:
        s = s.replace_band(
            b, radius=1.0, min_radius_px=2.0, resolution=1, filter_radius=0, **PAPER_BEFORE[b]
        )
    return s.validate()


def test_paper_preset_is_the_papers_method():
    p = SSOSettings.preset("paper")
    assert p.estimator.name == "PAPER" and p.pattern.name == "TILE" and not p.temporal
    for b in BANDS:
        assert p.band(b).resolution == 1 and p.band(b).filter_radius == 0
    assert SSOSettings.preset("default") == SSOSettings()
    assert SSOSettings.preset("default").estimator.name == "HORIZON"


@pytest.mark.parametrize("scene", ["default", "cornell"])
def test_paper_preset_reproduces_the_paper_maps(renderer, scene):
    scene = make(scene)
    got, _ = _render(renderer, scene, SSOSettings.preset("paper").validate())
    want, _ = _render(renderer, scene, _paper_before())
    for name in ("low", "mid", "high", "obscurance", "obscurance_rgb", "final"):
        assert np.array_equal(getattr(got, name), getattr(want, name)), name
    # and it is not what the default draws
    default, _ = _render(renderer, scene, SSOSettings().validate())
    assert not np.array_equal(default.obscurance, got.obscurance)


def test_unknown_preset_names_the_choices():
    with pytest.raises(SettingsError, match="unknown preset 'gtao'") as e:
        SSOSettings.preset("gtao")
    assert "default, paper" in e.value.fix


def test_preset_flag_and_settings_key(tmp_path):
    from obscurances.cli import main
    from obscurances.settings_io import load_settings

    out = tmp_path / "out"
    assert (
        main(["render", "cornell", "--size", "48x36", "--preset", "paper", "--out", str(out)]) == 0
    )
    with np.load(out / "maps.npz") as z:
        written = SSOSettings.from_dict(__import__("json").loads(str(z["settings"])))
    assert written.estimator.name == "PAPER" and written.band("low").resolution == 1
    # a file's own key, with its other keys on top of the preset
    f = tmp_path / "s.toml"
    f.write_text('preset = "paper"\n[mid]\nangle = 50.0\n')
    s = load_settings(f)
    assert s.band("mid").angle == 50.0 and s.band("low") == SSOSettings.preset("paper").low


def test_viewer_shows_the_paper_preset(display, tmp_path, renderer):  # noqa: F811
    """``view --preset paper``: the window draws what ``render --preset paper`` draws (a preset
    is a settings base, so the view's sequence default, temporal accumulation, stays off)."""
    from obscurances.api import frame_camera
    from obscurances.loaders import load_scene
    from obscurances.output import images

    from . import test_viewer as tv

    size = ["--size", tv.SIZE, "--frames", "3", "--hide-ui", "--screenshot", "shot.png"]
    tv.view(display, tmp_path, "cornell", "--preset", "paper", *size)
    scene = load_scene("cornell")
    camera = frame_camera(scene, (tv.W, tv.H))
    paper = SSOSettings.preset("paper")
    expected = images(tv.offscreen(renderer, scene, camera, settings=paper))["final"]
    tv.assert_matches("viewer_preset_paper", tv.png(tmp_path / "shot.png"), expected)


def test_bleeding_default_is_the_reports_choice():
    """The default bleeding is the variant of lowest error after one gain in
    docs/bench/bleeding_choice.json (benchmarks/bleeding_choice.py; docs/quality.md)."""
    import json
    from pathlib import Path

    doc = Path(__file__).resolve().parents[1] / "docs" / "bench" / "bleeding_choice.json"
    best = json.loads(doc.read_text())["summary"]["best"]["sso_gain_rmse"]
    fields = dict(kv.split("=") for kv in best.split(","))
    s = SSOSettings()
    assert s.normalize_bleeding == (fields["normalize"] == "on")
    assert s.bleeding == float(fields["bleeding"])
