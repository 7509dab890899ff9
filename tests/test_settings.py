"""Settings, constants and the uniform blocks generated from them."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from obscurances import Camera
from obscurances.builtin import make
from obscurances.errors import SettingsError
from obscurances.renderer import Renderer
from obscurances.settings import (
    BANDS,
    SSOSettings,
    band_constants,
    combine_constants,
    composite_constants,
    rotation_tile,
    sample_kernel,
)


def test_uniform_block_sizes_match_the_compiled_shaders(renderer):
    settings = SSOSettings()
    for b in BANDS:  # one sample count, so that every band program has the same block size
        settings = settings.replace_band(b, samples=12)
    settings = settings.validate()
    renderer = Renderer(renderer.ctx)  # its own program cache: only this frame's programs
    renderer.set_scene(make("plane"))
    renderer.render(Camera((0, 0, 5), (0, 0, 0)), settings, (32, 24))
    programs = list(renderer.programs._programs.values())
    blocks = {}
    for prog in programs:
        for name in ("BandConstants", "CombineConstants", "CompositeConstants"):
            if name in prog:
                blocks[name] = prog[name].size
    c = renderer.constants["high"]
    assert blocks["BandConstants"] == c.nbytes() == len(c.pack())
    assert blocks["CombineConstants"] == combine_constants(settings).nbytes()
    assert blocks["CompositeConstants"] == composite_constants(settings).nbytes()


def test_band_constants_from_settings():
    s = SSOSettings().replace_band("mid", angle=60.0, dmax=0.1, samples=7, max_radius=0.5)
    c = band_constants(s, "mid", diagonal=10.0, focal_px=300.0, height_px=200)
    assert c.d_max == pytest.approx(1.0)
    assert c.cos_limit == pytest.approx(0.5)
    assert c.bias == pytest.approx(s.bias * 1.0)
    assert c.max_radius_px == pytest.approx(100.0)
    assert c.kernel.shape == (7, 4) and c.samples == 7
    absolute = s.replace_band("mid", dmax_abs=2.5)
    assert band_constants(absolute, "mid", 10.0, 300.0, 200).d_max == 2.5


def test_sample_pattern_is_seeded_and_in_the_unit_disk():
    a, b = sample_kernel(32, 1, "low"), sample_kernel(32, 1, "low")
    assert np.array_equal(a, b)
    assert not np.array_equal(a, sample_kernel(32, 2, "low"))
    assert not np.array_equal(a, sample_kernel(32, 1, "high"))
    r = np.hypot(a[:, 0], a[:, 1])
    assert r.max() <= 1.0
    # Equal-area strata: sample i lies in the ring [sqrt(i/N), sqrt((i+1)/N)).
    i = np.arange(32)
    assert np.all(r >= np.sqrt(i / 32) - 1e-6) and np.all(r <= np.sqrt((i + 1) / 32) + 1e-6)
    rot = rotation_tile(1, "low")
    assert np.allclose(np.hypot(rot[:, 0], rot[:, 1]), 1.0, atol=1e-6)
    angles = np.sort(np.mod(np.arctan2(rot[:, 1], rot[:, 0]), 2 * math.pi))
    assert np.all(np.diff(angles) > 0)  # one per stratum of the full turn


def test_settings_json_round_trip():
    s = SSOSettings(
        transfer="exp",
        estimator="hemisphere",
        combine="mean",
        seed=9,
        ambient_color=(1.0, 0.9, 0.8),
    ).replace_band("low", samples=5, dmax_abs=3.0)
    d = json.loads(s.to_json())
    assert d["transfer"] == "exp" and d["low"]["samples"] == 5
    assert SSOSettings.from_dict(d) == s
    with pytest.raises(SettingsError, match="unknown setting"):
        SSOSettings.from_dict({"nope": 1})


def test_resolved_fixes_every_reach_in_world_units():
    r = SSOSettings().resolved(20.0)
    for b in BANDS:
        assert r.band(b).dmax_abs == pytest.approx(SSOSettings().band(b).dmax * 20.0)


@pytest.mark.parametrize(
    ("change", "flag"),
    [
        ({"band": "low", "dmax": 0.0}, "--low-dmax"),
        ({"band": "low", "dmax": -1.0}, "--low-dmax"),
        ({"band": "high", "angle": 0.0}, "--high-angle"),
        ({"band": "high", "angle": 90.5}, "--high-angle"),
        ({"band": "mid", "samples": 0}, "--mid-samples"),
        ({"band": "mid", "samples": 2.5}, "--mid-samples"),
        ({"band": "low", "dmax_abs": 0.0}, "--low-dmax-abs"),
        ({"bleeding": 1.5}, "--bleeding"),
        ({"ambient": float("nan")}, "--ambient"),
    ],
)
def test_out_of_range_settings_name_their_flag(change, flag):
    change = dict(change)
    band = change.pop("band", None)
    s = SSOSettings().replace_band(band, **change) if band else SSOSettings().replace(**change)
    with pytest.raises(SettingsError) as info:
        s.validate()
    assert flag in str(info.value) and "\n" not in str(info.value)


def test_angle_of_ninety_degrees_is_allowed():
    SSOSettings().replace_band("high", angle=90.0).validate()


def test_unknown_choice_is_a_settings_error():
    with pytest.raises(SettingsError, match="use one of sqrt, linear, exp, ao"):
        SSOSettings(transfer="cubic")


def test_settings_errors_carry_their_key_and_each_front_end_words_it(tmp_path):
    from obscurances.errors import SettingsError
    from obscurances.settings_io import load_settings
    from obscurances.viewer.panel import panel_label

    with pytest.raises(SettingsError) as e:
        SSOSettings().replace_band("low", dmax=-1.0).validate()
    err = e.value
    assert err.key == "low.dmax"
    assert str(err).startswith("--low-dmax = -1 is outside")  # the command line's flag
    assert str(err.worded(lambda k: k)).startswith("low.dmax = -1")  # a settings file's key
    assert str(err.worded(panel_label)).startswith("low band: dmax = -1")  # the viewer's label
    f = tmp_path / "bad.toml"
    f.write_text("seed = -3\n")
    with pytest.raises(SettingsError, match=r"'.*bad.toml': seed -3 is not a whole number"):
        load_settings(f)
