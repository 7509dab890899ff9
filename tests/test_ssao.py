"""Crytek SSAO (``ssao.frag``, ``twins.ssao``): GPU against its NumPy twin, and a plane seen
head-on is open (half of every sphere lies below it: the accessibility 1/2, times 2)."""

from __future__ import annotations

import numpy as np
import pytest

from obscurances import Camera, SSOSettings, render_scene
from obscurances.builtin import make
from obscurances.passes import ESTIMATORS
from obscurances.settings import Falloff

from .peer_checks import check_against_twin

# The high band's default reach projects below a pixel at 96 x 72: widened so it sees something.
BASE = ESTIMATORS["ssao"].published_settings(SSOSettings(low_source="screen"))
BASE = BASE.replace_band("high", dmax=0.06)


@pytest.mark.parametrize(
    "label, settings",
    [
        ("sqrt_ign", BASE),
        ("ao_hash", BASE.replace(transfer="ao", pattern="hash", seed=5)),
        (
            "linear_tile_full",
            BASE.replace(transfer="linear", pattern="tile").replace_band("low", resolution=1),
        ),
    ],
)
def test_ssao_matches_its_twin(renderer, label, settings):
    # Crytek SSAO has no falloff to replace (ssao.frag): only its own.
    check_against_twin(renderer, make("default"), settings, label, falloffs=(Falloff.OWN,))


def test_plane_seen_head_on_is_open(renderer):
    maps = render_scene(
        "plane",
        size=(96, 72),
        camera=Camera((0, 0, 5), (0, 0, 0)),
        settings=BASE,
        renderer=renderer,
    )
    assert maps.mask.mean() > 0.2
    assert np.all(maps.obscurance[maps.mask] == 1.0)
