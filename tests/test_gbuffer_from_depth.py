"""depth.py: a G-buffer rebuilt from a depth buffer and a projection matrix.

The ground truth is the package's own renderer: its G-buffer pass draws a 24-bit depth buffer
beside the positions and normals, which is read back here with glReadPixels (bottom row first,
flipped) and handed to :func:`gbuffer_from_depth` with ``Maps.projection``.

Tolerances, and why:
* positions within 1e-5 of the point's distance (a window depth quantised to 24 bits moves z by
  about z/near · z · 2^-24, below that for these scenes' fitted clip planes; measured on llvmpipe:
  under 1e-6);
* normals within 0.5° on flat parts, a pixel whose 8 neighbours lie on its own plane (measured on
  llvmpipe: 0.26° at most, on the ``wall`` scene's grazing floor). Pixels at creases and
  silhouettes are not flat parts; the silhouette rule has a test of its own.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from obscurances import SSOSettings, render_scene
from obscurances.camera import Camera
from obscurances.errors import SettingsError
from obscurances.gbuffer_from_depth import flat_normals, gbuffer_from_depth, positions_from_depth

SCENES = ["cornell", "default", "wall", "city", "crease"]
SIZE = (160, 120)


def _gl_depth(renderer, shape) -> np.ndarray:
    h, w = shape
    fbo = renderer.ctx.framebuffer(depth_attachment=renderer.gbuffer.depth)
    try:
        raw = fbo.read(attachment=-1, dtype="f4", components=1)
    finally:
        fbo.release()
    return np.frombuffer(raw, np.float32).reshape(h, w)[::-1]


def _flat_parts(maps) -> np.ndarray:
    """Pixels whose 8 neighbours are covered and on the pixel's plane (normal and offset)."""
    h, w = maps.mask.shape
    n = maps.normal.astype(np.float64)
    p = maps.position.astype(np.float64)
    dist = np.linalg.norm(p, axis=-1)
    pn, pp = np.pad(n, ((1, 1), (1, 1), (0, 0))), np.pad(p, ((1, 1), (1, 1), (0, 0)))
    pm = np.pad(maps.mask, 1)
    flat = maps.mask.copy()
    for di in (-1, 0, 1):
        for dj in (-1, 0, 1):
            sl = (slice(1 + di, 1 + di + h), slice(1 + dj, 1 + dj + w))
            flat &= pm[sl] & ((pn[sl] * n).sum(-1) > 0.99999)
            flat &= np.abs(((pp[sl] - p) * n).sum(-1)) < 1e-4 * dist
    return flat


@pytest.mark.parametrize("name", SCENES)
def test_rebuilt_gbuffer_matches_the_renderers(name, renderer):
    maps = render_scene(name, size=SIZE, renderer=renderer)
    depth = _gl_depth(renderer, maps.mask.shape)
    g = gbuffer_from_depth(depth, maps.projection)
    np.testing.assert_array_equal(g.mask, maps.mask)
    dist = np.linalg.norm(maps.position, axis=-1)[maps.mask]
    err = np.linalg.norm(g.position - maps.position, axis=-1)[maps.mask]
    assert (err <= 1e-5 * dist).all(), f"max relative error {np.max(err / dist):.2e}"
    flat = _flat_parts(maps)
    assert flat.sum() > 0.2 * maps.mask.sum()  # the check covers a good part of the image
    cos = np.clip((g.normal * maps.normal).sum(-1), -1.0, 1.0)
    angle = np.degrees(np.arccos(cos))[flat]
    assert angle.max() < 0.5, f"{name}: {angle.max():.3f} degrees"
    np.testing.assert_allclose(g.albedo[maps.mask], 0.5)
    assert (g.position[~maps.mask] == 0).all() and (g.normal[~maps.mask] == 0).all()


def test_linear_view_depth_gives_the_same_positions(renderer):
    maps = render_scene("cornell", size=SIZE, renderer=renderer)
    linear = np.where(maps.mask, -maps.position[:, :, 2], np.nan)  # PyVista's NaN background
    pos, mask = positions_from_depth(linear, maps.projection, kind="linear")
    np.testing.assert_array_equal(mask, maps.mask)
    dist = np.linalg.norm(maps.position, axis=-1)[mask]
    assert (np.linalg.norm(pos - maps.position, axis=-1)[mask] <= 1e-5 * dist).all()
    # Blender's background value, cut by background_depth
    blender = np.where(maps.mask, -maps.position[:, :, 2], 1e10)
    _, mask2 = positions_from_depth(blender, maps.projection, "linear", background_depth=1e9)
    np.testing.assert_array_equal(mask2, maps.mask)


def _two_planes(planes, convex=None):
    """Camera-space positions and true normals of two planes seen by a 60x80 camera.

    ``convex=None``: plane 0 on the left half, plane 1 on the right (a step: a silhouette);
    True: the solid behind both (a ridge, the farther hit); False: in front of either (a valley).
    """
    h, w = 60, 80
    proj = Camera((0, 0, 0), (0, 0, -1), fov=50.0, near=0.5, far=50.0).projection(w / h)
    y, x = np.mgrid[0:h, 0:w].astype(np.float64)
    xn, yn = (2 * x + 1) / w - 1, 1 - (2 * y + 1) / h
    rx, ry = xn / proj[0, 0], yn / proj[1, 1]  # the pixel ray (rx, ry, -1)
    # planes n·p = c; the ray hits at t = c / n·r
    ts = [c / (n[0] * rx + n[1] * ry - n[2]) for n, c in planes]
    if convex is None:
        pick = (x >= w // 2).astype(int)
    else:
        pick = (ts[1] > ts[0]).astype(int) if convex else (ts[1] < ts[0]).astype(int)
    t = np.where(pick == 1, ts[1], ts[0])
    normals = np.array([n / np.linalg.norm(n) for n, _ in planes])[pick]
    pos = np.stack([rx * t, ry * t, -t], axis=-1)
    return pos, normals, proj


def _step_scene():
    """A tilted plane in front (left half) of a farther tilted plane (right half)."""
    return _two_planes([(np.array([0.3, 0.2, 1.0]), -3.0), (np.array([-0.4, 0.1, 1.0]), -9.0)])


@pytest.mark.parametrize("convex", [True, False])
def test_crease_pixels_take_the_normal_of_their_own_face(convex):
    """A box edge seen at a slant: one face nearly faces the camera, the other is grazing. The
    smaller-depth-step rule alone mixes the faces along the edge; extrapolation does not."""
    planes = [(np.array([1.0, 0.0, 0.35]), -1.2), (np.array([-0.25, 0.0, 1.0]), -4.0)]
    pos, normals, _ = _two_planes(planes, convex=convex)
    n = flat_normals(pos, np.ones(pos.shape[:2], bool))
    angle = np.degrees(np.arccos(np.clip((n * normals).sum(-1), -1, 1)))
    # float32 rounding of the grazing face: 0.011 degrees; the depth-step rule alone was off by
    # 15-17 degrees on the 60 pixels along the edge
    assert angle.max() < 0.05


def test_silhouette_pixels_take_the_normal_of_their_own_surface():
    pos, normals, _ = _step_scene()
    mask = np.ones(pos.shape[:2], bool)
    n = flat_normals(pos, mask)
    angle = np.degrees(np.arccos(np.clip((n * normals).sum(-1), -1, 1)))
    assert angle.max() < 0.01  # the two columns at the step included
    # a central difference bridges the step: the rule is what keeps those columns right
    c = pos.shape[1] // 2
    central = np.cross(pos[2, c - 1] - pos[0, c - 1], pos[1, c] - pos[1, c - 2])
    central /= np.linalg.norm(central)
    assert np.degrees(np.arccos(abs(central @ normals[1, c - 1]))) > 10


def test_window_depth_round_trip_of_the_step():
    pos, _, proj = _step_scene()
    clip = np.concatenate([pos, np.ones((*pos.shape[:2], 1))], -1) @ proj.T
    depth = (0.5 * clip[..., 2] / clip[..., 3] + 0.5).astype(np.float32)
    depth[0, 0] = 1.0  # cleared: background
    back, mask = positions_from_depth(depth, proj)
    assert not mask[0, 0] and mask.sum() == mask.size - 1
    rel = np.linalg.norm(back - pos, axis=-1)[mask] / np.linalg.norm(pos, axis=-1)[mask]
    assert rel.max() < 1e-5


def test_albedo_uint8_is_decoded_from_srgb():
    pos, _, proj = _step_scene()
    lin = -pos[..., 2]
    img = np.full((*lin.shape, 3), 188, np.uint8)  # sRGB 188 = linear 0.5
    g = gbuffer_from_depth(lin, proj, kind="linear", albedo=img)
    np.testing.assert_allclose(g.albedo, 0.5, atol=3e-3)


@pytest.mark.parametrize(
    ("depth", "proj", "kind", "match"),
    [
        (np.zeros((4, 4, 2)), np.eye(4), "window", "expected \\(H, W\\)"),
        (np.zeros((4, 4)), np.eye(3), "window", "projection"),
        (np.zeros((4, 4)), np.zeros((4, 4)), "window", "singular"),
        (np.zeros((4, 4)), np.eye(4), "ndc", "kind"),
        (np.ones((4, 4)), np.eye(4), "window", "no surface pixels"),
    ],
)
def test_mistakes_are_named(depth, proj, kind, match):
    with pytest.raises(SettingsError, match=match):
        gbuffer_from_depth(depth, proj, kind=kind)


def test_compute_obscurances_takes_a_depth_buffer(renderer):
    """The API hook: depth and projection alone give the frame's obscurance back."""
    from obscurances import compute_obscurances

    maps = render_scene("cornell", size=SIZE, renderer=renderer)
    depth = _gl_depth(renderer, maps.mask.shape)
    # A frame's settings string is taken back as it was, but for its low band's source: the
    # frame drew it from the scene's voxel grid, which a G-buffer alone does not have (asking
    # for it is an error), so the arrays' frames draw it from the screen.
    settings = SSOSettings.from_dict(json.loads(maps.settings)).replace(low_source="screen")
    own = compute_obscurances(
        maps.position, maps.normal, maps.albedo, maps.projection, settings,
        mask=maps.mask, renderer=renderer,
    )  # fmt: skip
    got = compute_obscurances(
        projection=maps.projection, settings=settings, depth=depth, albedo=maps.albedo,
        renderer=renderer,
    )  # fmt: skip
    np.testing.assert_array_equal(got.mask, maps.mask)
    diff = np.abs(got.obscurance - own.obscurance)[maps.mask]
    # the rebuilt flat normals differ from the drawn ones at creases only
    assert diff.mean() < 5e-3 and np.percentile(diff, 95) < 0.02, (diff.mean(), diff.max())
    grey = compute_obscurances(projection=maps.projection, depth=depth, renderer=renderer)
    np.testing.assert_allclose(grey.albedo[maps.mask], 0.5, atol=0.01)
    with pytest.raises(SettingsError, match="both position and depth"):
        compute_obscurances(maps.position, projection=maps.projection, depth=depth)
    with pytest.raises(SettingsError, match="projection"):
        compute_obscurances(depth=depth)


def test_maps_settings_string_renders_the_same_frame(renderer):
    from obscurances import SSOSettings

    settings = SSOSettings(bleeding=0.3, normalize_bleeding=False)
    first = render_scene("wall", size=(64, 48), settings=settings, renderer=renderer)
    again = render_scene("wall", size=(64, 48), settings=first.settings, renderer=renderer)
    np.testing.assert_array_equal(again.final, first.final)
    assert again.settings == first.settings
    with pytest.raises(SettingsError, match="JSON"):
        render_scene("wall", size=(64, 48), settings="bleeding=0.3", renderer=renderer)
