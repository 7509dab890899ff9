"""HBAO (``hbao.frag``, ``twins.hbao``): GPU against its NumPy twin, and a plane is exactly
open (no sample rises above its tangent plane, let alone the angle bias above it)."""

from __future__ import annotations

import numpy as np
import pytest

from obscurances import Camera, SSOSettings, render_scene
from obscurances.builtin import make
from obscurances.passes import ESTIMATORS

from .peer_checks import check_against_twin, every_band

BASE = ESTIMATORS["hbao"].published_settings(SSOSettings(low_source="screen"))


@pytest.mark.parametrize(
    "label, settings",
    [
        ("sqrt_ign", BASE),
        ("exp_hash", BASE.replace(transfer="exp", pattern="hash", seed=3)),
        (
            "ao_tile_more",
            every_band(BASE.replace(transfer="ao", pattern="tile"), slices=6, steps=9),
        ),
    ],
)
def test_hbao_matches_its_twin(renderer, label, settings):
    check_against_twin(renderer, make("default"), settings, label)


@pytest.mark.parametrize("eye", [(0, 0, 5), (1.5, 1.0, 4)])
def test_plane_is_exactly_open(renderer, eye):
    maps = render_scene(
        "plane", size=(96, 72), camera=Camera(eye, (0, 0, 0)), settings=BASE, renderer=renderer
    )
    assert maps.mask.mean() > 0.2
    assert np.all(maps.obscurance[maps.mask] == 1.0)
