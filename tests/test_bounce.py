"""The one-bounce reference (obscurances.bounce) against closed forms and quadrature.

Each ray's value is R(Q) when it hits within d_max and 1 otherwise; with h the cosine-weighted
fraction of rays that hit, the mean is 1 − h (1 − c) per channel for occluders of colour c, and
its variance h (1 − h)(1 − c)². h comes from the quadrature of tests/test_trace.py (its
binary-AO transfer, ρ = 0, gives E[v] = 1 − h). Tolerance: 4 standard errors + 1e-6.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from obscurances import SSOSettings, render_scene, twins
from obscurances.bounce import bounce_points, default_dmax, final_error, trace_bounce
from obscurances.builtin import make
from obscurances.errors import SettingsError
from obscurances.settings import composite_constants
from obscurances.trace import SceneTracer

from .test_trace import EPS, RHO, _cube, _floor_and_wall, _floor_points, _part, _quad, _wall_moments

pytest.importorskip("embreex", reason="the reference tracer needs embreex (pip install embreex)")

WALL = np.array([0.9, 0.3, 0.1])


def test_floor_beside_a_coloured_wall_matches_quadrature():
    x0, spp, count, dmax = 0.3, 256, 256, 1.0
    tracer = SceneTracer(_floor_and_wall(x0, tuple(WALL)))
    pts, nrm = _floor_points(count)
    b = bounce_points(tracer, pts, nrm, dmax, spp=spp, seed=5, offsets=EPS).astype(np.float64)
    open_fraction, _, _ = _wall_moments(x0, dmax, RHO["ao"])
    h = 1.0 - open_fraction
    assert 0.05 < h < 0.5
    for ch in range(3):
        expected = 1.0 - h * (1.0 - WALL[ch])
        sd = math.sqrt(h * (1 - h) * (1 - WALL[ch]) ** 2 / (spp * count))
        assert abs(b[:, ch].mean() - expected) < 4 * sd + 1e-6, (ch, b[:, ch].mean(), expected)


def test_a_wall_beyond_the_reach_is_open():
    tracer = SceneTracer(_floor_and_wall(0.3, tuple(WALL)))
    pts, nrm = _floor_points(64)
    b = bounce_points(tracer, pts, nrm, 0.29, spp=64, offsets=EPS)
    assert np.all(b == 1.0)


def test_closed_box_gives_its_albedo():
    scene = _cube(0.4)
    for p in scene.parts:
        p.base_color = np.asarray(WALL, np.float32)
    pts = np.zeros((32, 3))
    nrm = np.tile([0.0, 1.0, 0.0], (32, 1))
    b = bounce_points(SceneTracer(scene), pts, nrm, 1.0, spp=64, offsets=np.zeros(32))
    np.testing.assert_allclose(b, np.tile(WALL, (32, 1)), rtol=1e-6)


def test_open_plane_is_one_and_threads_do_not_matter():
    from obscurances.scene import Scene

    plane = Scene([_part(_quad((-2, -2, 0), (4, 0, 0), (0, 4, 0)))]).validate()
    pts = np.c_[np.random.default_rng(0).uniform(-1, 1, (600, 2)), np.zeros(600)]
    nrm = np.tile([0.0, 0.0, 1.0], (600, 1))
    tracer = SceneTracer(plane)
    assert np.all(bounce_points(tracer, pts, nrm, 1.0, spp=16) == 1.0)
    wall = SceneTracer(_floor_and_wall(0.3, tuple(WALL)))
    fp, fn = _floor_points(600)
    one = bounce_points(wall, fp, fn, 1.0, spp=16, seed=2, threads=1, offsets=EPS)
    two = bounce_points(wall, fp, fn, 1.0, spp=16, seed=2, threads=2, offsets=EPS)
    np.testing.assert_array_equal(one, two)
    other = bounce_points(wall, fp, fn, 1.0, spp=16, seed=3, threads=2, offsets=EPS)
    assert not np.array_equal(one, other)


def test_trace_bounce_on_a_frame(_renderer, ctx):
    scene = make("cornell")
    settings = SSOSettings()
    maps = render_scene(scene, size=(48, 36), settings=settings, renderer=_renderer)
    b = trace_bounce(scene, maps, settings, spp=16, seed=1)
    assert b.dmax == pytest.approx(0.25 * scene.diagonal)
    assert b.dmax == default_dmax(settings, scene.diagonal)
    assert np.all(b.irradiance[~b.mask] == 1.0)
    inside = b.irradiance[b.mask]
    assert inside.min() < 0.9 and inside.max() <= 1.0
    # the red and green walls tint what faces them: some pixels are redder, some greener
    assert (inside[:, 0] - inside[:, 1]).max() > 0.05 and (inside[:, 1] - inside[:, 0]).max() > 0.05
    expected = twins.composite(
        maps.normal, maps.albedo, maps.mask, b.irradiance,
        composite_constants(settings.resolved(scene.diagonal)),
    )  # fmt: skip
    np.testing.assert_array_equal(b.final, expected)
    assert final_error(b.final, b) == {"rmse": 0.0, "bias": 0.0, "gain_rmse": 0.0, "hue_rmse": 0.0}
    darker = final_error(b.final * 0.5, b)
    assert darker["bias"] < 0 and darker["rmse"] > 0
    # brightness alone: no hue error, and the gain takes it out
    assert darker["hue_rmse"] == pytest.approx(0.0, abs=1e-9)
    assert darker["gain_rmse"] == pytest.approx(0.0, abs=1e-6)


def test_mistakes_are_named():
    tracer = SceneTracer(_cube(0.4))
    with pytest.raises(SettingsError, match="d_max"):
        bounce_points(tracer, np.zeros((1, 3)), [[0, 1, 0]], 0.0)
    with pytest.raises(SettingsError, match="spp"):
        bounce_points(tracer, np.zeros((1, 3)), [[0, 1, 0]], 1.0, spp=0)
