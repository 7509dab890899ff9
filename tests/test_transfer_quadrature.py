"""Transfer functions and the estimators' acceptance against their definitions (issue 14, item 12).

The GPU and its NumPy twin follow the same text, so a bug written into both (the exp transfer's
normalisation dropped, sqrt computing the linear form) passes every twin comparison. Here the
expected values come from the definitions alone (``settings.Transfer``'s docstrings, the paper's
acceptance rule), on G-buffers built so that they are known in closed form:

* a *cone* around the centre pixel P (normal toward the camera): each pixel q holds the point
  ``P + n * alpha * d_max * |q - P| / R`` with R the screen sampling radius, so a sample at
  kernel radius r finds an occluder at x = d / d_max = alpha r. The kernel is stratified in area
  (r² uniform), so the paper's estimate at P is the stratified quadrature of
  ``∫₀¹ ρ(alpha √u) du``, compared with ``scipy.integrate.quad`` of the definition.
* a *shell* at x = 0.5 whose directions make a fixed angle with n: just inside the limit angle
  every sample is accepted (the paper gives ρ(0.5) exactly), just outside none is (1, open).
* a *dome*, the near side of a sphere of radius x d_max around P as a camera sees it: every hit
  of the horizon estimator lies at x, so each transfer's map is ``1 - S (1 - ρ(x))`` with one
  closed share S (measured by ``ao``), and 1 where x is beyond the reach.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import quad

from obscurances import SSOSettings, compute_obscurances, twins
from obscurances.settings import Transfer

N = 81  # image side; P is the centre pixel
C = N // 2
R = 30.0  # screen sampling radius in pixels (min_radius_px = max_radius * N)
DEPTH = 2.0  # P at (0, 0, -DEPTH), facing the camera
E1 = 1.0 - math.exp(-1.0)

DEFINITIONS = {  # ρ(x) as settings.Transfer documents each
    "sqrt": math.sqrt,
    "linear": lambda x: x,
    "exp": lambda x: (1.0 - math.exp(-x)) / E1,
    "ao": lambda x: 0.0,
}


def _projection() -> np.ndarray:
    f = 1.0 / math.tan(math.radians(45.0) / 2.0)
    p = np.zeros((4, 4))
    p[0, 0], p[1, 1], p[2, 2], p[2, 3], p[3, 2] = f, f, -1.0, -0.2, -1.0
    return p


def _settings(transfer: str, estimator: str, angle: float = 65.0, samples: int = 12):
    """The high band alone (low and mid off), full size, unfiltered, d_max = 1 world unit, and
    a screen radius of R pixels whatever the depth."""
    s = SSOSettings(transfer=transfer, estimator=estimator, seed=4)
    s = s.replace_band("low", enabled=False).replace_band("mid", enabled=False)
    return s.replace_band(
        "high",
        dmax_abs=1.0,
        angle=angle,
        samples=samples,
        min_radius_px=R,
        max_radius=R / N,
        resolution=1,
        filter_radius=0,
    ).validate()


def _offsets() -> tuple[np.ndarray, np.ndarray]:
    """Screen offset of every pixel from P: (dx right, dy up) in pixels."""
    rows, cols = np.mgrid[0:N, 0:N]
    return (cols - C).astype(np.float64), (C - rows).astype(np.float64)


def _gbuffer(points: np.ndarray) -> dict:
    """Camera-space G-buffer: pixel q holds P + ``points[q]`` (P itself at the centre)."""
    p = np.array([0.0, 0.0, -DEPTH])
    position = (p + points).astype(np.float32)
    position[C, C] = p
    normal = np.broadcast_to(np.float32([0, 0, 1]), (N, N, 3)).copy()
    albedo = np.ones((N, N, 3), np.float32)
    return {"position": position, "normal": normal, "albedo": albedo}


def _cone(alpha: float) -> dict:
    dx, dy = _offsets()
    t = alpha * np.hypot(dx, dy) / R  # distance from P along n, in units of d_max = 1
    return _gbuffer(np.stack([0 * t, 0 * t, t], -1))


def _shell(theta_deg: np.ndarray | float, x: float = 0.5) -> dict:
    """Every pixel at distance x d_max from P, at angle theta from n, toward its screen side."""
    dx, dy = _offsets()
    length = np.maximum(np.hypot(dx, dy), 1e-9)
    theta = np.radians(np.broadcast_to(theta_deg, dx.shape))
    side = np.sin(theta) * x
    return _gbuffer(np.stack([side * dx / length, side * dy / length, np.cos(theta) * x], -1))


def _at_p(renderer, gbuffer: dict, settings: SSOSettings) -> float:
    maps = compute_obscurances(
        **gbuffer, projection=_projection(), settings=settings, diagonal=1.0, renderer=renderer
    )
    return float(maps.high[C, C])


@pytest.mark.parametrize("name", sorted(DEFINITIONS))
def test_twin_transfer_is_its_definition(name):
    x = np.linspace(0.0, 0.999, 101, dtype=np.float32)
    expected = np.array([DEFINITIONS[name](float(v)) for v in x])
    np.testing.assert_allclose(twins.transfer(x, Transfer[name.upper()]), expected, atol=2e-6)


@pytest.mark.parametrize("alpha", [0.35, 0.85])
@pytest.mark.parametrize("name", sorted(DEFINITIONS))
def test_paper_estimate_is_the_quadrature_of_the_transfer(renderer, name, alpha):
    # 256 samples stratified in r²: the estimate at one pixel came within 7e-4 of the integral
    # for every transfer and alpha here (llvmpipe); a bug in ρ moves it by 0.1 or more.
    expected, _ = quad(lambda u: DEFINITIONS[name](alpha * math.sqrt(u)), 0.0, 1.0)
    got = _at_p(renderer, _cone(alpha), _settings(name, "paper", samples=256))
    assert got == pytest.approx(expected, abs=0.003), (name, alpha, got, expected)


@pytest.mark.parametrize("angle", [40.0, 65.0])
@pytest.mark.parametrize("transfer", ["sqrt", "exp"])
def test_paper_ignores_an_occluder_just_outside_the_limit_angle(renderer, angle, transfer):
    settings = _settings(transfer, "paper", angle=angle)
    inside = _at_p(renderer, _shell(angle - 3.0), settings)
    outside = _at_p(renderer, _shell(angle + 3.0), settings)
    assert inside == pytest.approx(DEFINITIONS[transfer](0.5), abs=1e-3)
    assert outside == pytest.approx(1.0, abs=1e-6), "an occluder outside the cone was accepted"


@pytest.mark.parametrize("transfer", ["sqrt", "linear"])
def test_paper_averages_the_accepted_samples_only(renderer, transfer):
    # Left half of the screen inside the cone, right half outside: the paper's sum / count
    # is ρ(0.5) whatever the share accepted; the hemisphere estimator counts the rest as open.
    dx, _ = _offsets()
    shell = _shell(np.where(dx < 0, 62.0, 68.0))
    rho = DEFINITIONS[transfer](0.5)
    paper = _at_p(renderer, shell, _settings(transfer, "paper"))
    hemisphere = _at_p(renderer, shell, _settings(transfer, "hemisphere"))
    assert paper == pytest.approx(rho, abs=1e-3)
    assert rho + 0.2 * (1 - rho) < hemisphere < 1 - 0.2 * (1 - rho), hemisphere


def test_hemisphere_counts_open_samples_as_one(renderer):
    settings = _settings("sqrt", "hemisphere")
    assert _at_p(renderer, _shell(70.0), settings) == pytest.approx(1.0, abs=1e-6)
    # Every sample accepted at x = 0.5 (none lands on P itself at this radius and count).
    assert _at_p(renderer, _shell(55.0), settings) == pytest.approx(math.sqrt(0.5), abs=1e-3)


def _horizon(transfer: str) -> SSOSettings:
    # 2 slices x 4 steps, whatever the defaults: the shares below are those of this sampling.
    return _settings(transfer, "horizon", angle=90.0).replace_band("high", slices=2, steps=4)


def _dome(x: float) -> dict:
    """What a pinhole camera at the origin sees of a sphere of radius x d_max around P (its
    near side: the hemisphere over P's tangent plane), background around it; P at the centre.
    Every surface point but P lies exactly x d_max from P."""
    f = _projection()[1, 1] * N / 2.0  # focal length in pixels, as the renderer takes it
    rows, cols = np.mgrid[0:N, 0:N]
    ray = np.stack([(cols + 0.5 - N / 2) / f, (N / 2 - rows - 0.5) / f, -np.ones((N, N))], -1)
    ray /= np.linalg.norm(ray, axis=-1, keepdims=True)
    centre = np.array([0.0, 0.0, -DEPTH])
    b = ray @ centre
    disc = b * b - (DEPTH * DEPTH - x * x)
    mask = disc > 0
    t = b - np.sqrt(np.maximum(disc, 0.0))
    g = _gbuffer(np.where(mask[..., None], ray * t[..., None] - centre, 0.0))
    mask[C, C] = True
    return {**g, "mask": mask}


def test_horizon_counts_hits_beyond_the_reach_as_open(renderer):
    # Every surface the slices meet lies 1.5 d_max from P: each sector it closes is open.
    assert _at_p(renderer, _dome(1.5), _horizon("sqrt")) == pytest.approx(1.0, abs=1e-6)
    # The same dome within reach closes sectors (ao: their share alone): the test can fail.
    assert _at_p(renderer, _dome(0.5), _horizon("ao")) < 0.9


def test_horizon_weighs_each_closed_sector_by_the_transfer(renderer):
    # Every hit is 0.5 d_max from P, so one closed share S (the geometry's) gives
    # 1 - S (1 - rho(0.5)) for every transfer; ao (rho = 0) measures S itself.
    dome = _dome(0.5)
    # S is what the depth buffer shows of the dome: 0.375 with 2 slices x 4 steps, 0.75 with
    # 16 x 64 (directions beyond 60 degrees from n meet the dome where the camera does not
    # see it: cos² 60° = 1/4 of the cosine-weighted hemisphere stays open).
    share = 1.0 - _at_p(renderer, dome, _horizon("ao"))
    assert share > 0.1
    for name in ("sqrt", "linear", "exp"):
        expected = 1.0 - share * (1.0 - DEFINITIONS[name](0.5))
        assert _at_p(renderer, dome, _horizon(name)) == pytest.approx(expected, abs=1e-4), name
