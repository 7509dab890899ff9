"""The per-band edge-aware filter (filter.frag, FilterPass, twins.filter).

* GPU against reference: the filtered band of every band, read back, against
  :func:`obscurances.twins.filter` of the unfiltered band read back from the same frame, with
  the same constants. The two sum the same taps in the same order; tolerance 1e-5 on every pixel
  (measured: under 6e-7, fp32 rounding of the weights).
* On a plane the filter's weights are min(R + 1 − |o|, a) per axis, a box as wide as the tile
  convolved with another box (settings.filter_plateau): from R = 2 on it cancels the 4 x 4
  rotation tile exactly; R = 1 (weights 1, 2, 1) only damps it.
* Analytic: a near object in front of a far wall, farther from it than any band's d_max, so the
  wall is exactly open. Filtering must leave the wall texels next to the silhouette unchanged
  (tolerance 1e-6: the weight across the depth edge is exactly 0) while it smooths the noise on
  the object.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from obscurances import Camera, SSOSettings, twins
from obscurances.builtin import make
from obscurances.camera import auto_camera
from obscurances.cli import build_parser, settings_from_args
from obscurances.errors import SettingsError
from obscurances.passes import read_gbuffer, read_texture
from obscurances.scene import MeshPart, Scene
from obscurances.settings import BANDS, FilterConstants

from .conftest import assert_images_close

SIZE = (96, 72)
ATOL = 1e-5


def _level(renderer, settings, b, maps):
    """The G-buffer (read back) that band ``b`` was computed and filtered on."""
    k = settings.band(b).resolution
    if k == 1:
        return {"position": maps.position, "normal": maps.normal, "mask": maps.mask}
    return read_gbuffer(renderer.levels[k])


def _frame(renderer, scene, settings, camera=None, size=SIZE):
    camera = camera or auto_camera(scene.bounds, aspect=size[0] / size[1])
    renderer.set_scene(scene)
    renderer.render(camera.with_clip_planes(scene.bounds), settings, size)
    return renderer.read_maps(settings)


@pytest.mark.parametrize("pattern", ["tile", "hash"])
def test_filter_matches_reference(renderer, pattern):
    settings = SSOSettings(pattern=pattern, seed=2).replace_band("high", filter_radius=2)
    maps = _frame(renderer, make("default"), settings.validate())
    for b in BANDS:
        g = _level(renderer, settings, b, maps)
        raw = read_texture(renderer.bands[b].output)
        gpu = read_texture(renderer.band_maps[b])
        c = renderer.filter_constants[b]
        assert c.radius == settings.band(b).filter_radius > 0
        ref = twins.filter(raw, g["position"], g["normal"], g["mask"], c)
        assert np.abs(gpu - raw)[g["mask"]].max() > 0.05, f"the {b} filter changed nothing"
        assert np.array_equal(gpu[~g["mask"]], raw[~g["mask"]])  # background passes through
        assert_images_close(f"filter_{b}_{pattern}", gpu, ref, ATOL)


def test_filter_block_size_matches_the_compiled_shader(renderer):
    _frame(renderer, make("plane"), SSOSettings().validate(), size=(32, 24))
    c = renderer.filter_constants["low"]
    sizes = {
        prog["FilterConstants"].size
        for prog in renderer.programs._programs.values()
        if "FilterConstants" in prog
    }
    assert sizes == {c.nbytes()} and len(c.pack()) == c.nbytes()


def test_radius_zero_turns_a_band_filter_off(renderer):
    settings = SSOSettings().replace_band("low", filter_radius=0)
    settings = settings.replace_band("high", enabled=False)
    _frame(renderer, make("default"), settings.validate())
    assert renderer.band_maps["low"] is renderer.bands["low"].output
    assert renderer.band_maps["mid"] is renderer.filters["mid"].output
    assert renderer.band_maps["high"] is renderer.bands["high"].output  # disabled: all ones


def test_defaults_filter_low_wide_mid_narrow_high_least():
    radii = [SSOSettings().band(b).filter_radius for b in BANDS]
    assert radii[0] > radii[1] > radii[2] >= 1
    # The two coarse bands' radii would cancel the 4 x 4 tile exactly (2 or more, see below);
    # the default pattern (IGN) has no tile, and the paper's preset no filter.
    assert min(radii[:2]) >= 2
    assert SSOSettings().pattern.name == "IGN"
    assert all(SSOSettings.preset("paper").band(b).filter_radius == 0 for b in BANDS)


def _plane_gbuffer(h: int, w: int):
    position = np.zeros((h, w, 3), np.float32)
    position[..., 0], position[..., 1] = np.meshgrid(np.arange(w) * 0.01, -np.arange(h) * 0.01)
    position[..., 2] = -5.0
    normal = np.zeros((h, w, 3), np.float32)
    normal[..., 2] = 1.0
    return position, normal, np.ones((h, w), bool)


@pytest.mark.parametrize(("radius", "removed"), [(2, True), (3, True), (6, True), (1, False)])
def test_trapezoid_cancels_the_rotation_tile_on_a_plane(radius, removed):
    h, w = 40, 48
    position, normal, mask = _plane_gbuffer(h, w)
    rng = np.random.default_rng(5)
    tile = rng.random((4, 4)).astype(np.float32) * 0.3
    smooth = np.linspace(0.4, 0.7, w, dtype=np.float32)[None, :].repeat(h, 0)
    noisy = smooth + np.tile(tile, (h // 4, w // 4))
    c = FilterConstants(focal_px=100.0, tau=1.0, radius=radius)
    band = lambda v: np.dstack([v, v, v, v])  # noqa: E731
    out = twins.filter(band(noisy), position, normal, mask, c)[..., 3]
    base = twins.filter(band(smooth), position, normal, mask, c)[..., 3]
    inner = (slice(radius, h - radius), slice(radius, w - radius))
    residual = out[inner] - base[inner]
    spread = residual.max() - residual.min()  # 0 when the tile became a constant
    if removed:  # the tile became its mean
        assert residual.mean() == pytest.approx(tile.mean(), abs=1e-5)
        assert spread < 1e-5, spread
    else:
        assert spread > 1e-3, spread


# -------------------------------------------------------------------------- near object, far wall
def _quad(corners, colour=(1.0, 1.0, 1.0)) -> MeshPart:
    return MeshPart(np.array(corners, np.float32), [[0, 1, 2], [0, 2, 3]], base_color=colour)


@pytest.fixture(scope="module")
def near_over_far() -> Scene:
    """A 12 x 9 wall at z = 0 and, 2 units in front of it, an L (floor and back panel, 2 wide)
    whose crease darkens: every band reaches less than 2, so the wall is open everywhere."""
    wall = _quad([(-6, -4.5, 0), (6, -4.5, 0), (6, 4.5, 0), (-6, 4.5, 0)])
    floor = _quad([(-1, -0.5, 3), (1, -0.5, 3), (1, -0.5, 2), (-1, -0.5, 2)])
    back = _quad([(-1, -0.5, 2), (1, -0.5, 2), (1, 0.5, 2), (-1, 0.5, 2)])
    return Scene([wall, floor, back], "near-over-far").validate()


def _dilate(mask: np.ndarray, steps: int) -> np.ndarray:
    out = mask.copy()
    for _ in range(steps):
        grown = out.copy()
        grown[1:] |= out[:-1]
        grown[:-1] |= out[1:]
        grown[:, 1:] |= out[:, :-1]
        grown[:, :-1] |= out[:, 1:]
        out = grown
    return out


def _world(position: np.ndarray, view: np.ndarray) -> np.ndarray:
    inv = np.linalg.inv(view.astype(np.float64))
    return position.astype(np.float64) @ inv[:3, :3].T + inv[:3, 3]


def test_filter_does_not_mix_across_the_silhouette_but_smooths_the_object(renderer, near_over_far):
    settings = SSOSettings()
    for b, reach in (("low", 1.0), ("mid", 0.4), ("high", 0.15)):
        settings = settings.replace_band(b, dmax_abs=reach)
    settings = settings.replace_band("high", filter_radius=2).validate()
    camera = Camera((0, 1.2, 7), (0, 0, 1.5), fov=45)
    maps = _frame(renderer, near_over_far, settings, camera, size=(160, 120))
    for b in BANDS:
        g = _level(renderer, settings, b, maps)
        world = _world(g["position"], maps.view)
        z = world[..., 2]
        wall = g["mask"] & (np.abs(z) < 1e-3)
        near = g["mask"] & (z > 1.0)
        ring = wall & _dilate(near, 3)  # wall texels within 3 band texels of the silhouette
        raw = read_texture(renderer.bands[b].output)[..., 3]
        filtered = read_texture(renderer.band_maps[b])[..., 3]
        assert ring.sum() >= 20 and near.sum() >= 40, (b, ring.sum(), near.sum())
        assert raw[wall].min() == 1.0, f"{b}: the wall must be open for this test"
        # Dark object texels next to the silhouette, which a filter blind to depth would smear
        # onto the wall:
        assert (raw[near & _dilate(wall, 2)] < 0.95).any(), b
        np.testing.assert_allclose(filtered[ring], raw[ring], atol=1e-6, err_msg=b)
        blind = dataclasses.replace(renderer.filter_constants[b], tau=1e9, normal_squarings=0)
        blurred = twins.filter(
            read_texture(renderer.bands[b].output), g["position"], g["normal"], g["mask"], blind
        )[..., 3]
        assert np.abs(blurred - raw)[ring].max() > 3e-3, f"{b}: the scene cannot show a leak"
        # Noise on the object's floor (the crease runs along x: the exact obscurance barely
        # changes along a row): the squared difference of neighbours along rows falls.
        floor = near & (np.abs(world[..., 1] + 0.5) < 1e-3)
        pairs = floor[:, 1:] & floor[:, :-1]
        rough = [float(np.mean(np.diff(m, axis=1)[pairs] ** 2)) for m in (raw, filtered)]
        assert rough[1] < rough[0] / 2, (b, rough)  # measured: 23x low, 3.8x mid, 33x high
    # At full size (the high band needs no upsampling) the wall next to the object is still
    # exactly open.
    z = _world(maps.position, maps.view)[..., 2]
    ring = maps.mask & (np.abs(z) < 1e-3) & _dilate(maps.mask & (z > 1.0), 3)
    assert maps.high[ring].min() == 1.0


# ---------------------------------------------------------------------------- settings and flags
def test_filter_radius_flags_are_generated_and_validated():
    args = build_parser().parse_args(
        ["render", "plane", "--high-filter-radius", "0", "--low-filter-radius", "11"]
    )
    s = settings_from_args(args)
    assert s.high.filter_radius == 0 and s.low.filter_radius == 11
    assert isinstance(s.low.filter_radius, int)
    for bad in (-1, 17, 2.5):
        with pytest.raises(SettingsError, match="--mid-filter-radius"):
            SSOSettings().replace_band("mid", filter_radius=bad).validate()
