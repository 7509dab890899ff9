"""GPU passes against their NumPy reference (obscurances.twins) on small images.

The reference reads the same G-buffer (read back from the GPU) and the same constants objects,
so the two agree to float rounding: tolerance 1e-4 per channel, with at most 0.5 % of pixels
allowed beyond it (a sample offset that lands within rounding of a texel edge can pick the
neighbouring texel on one side and not the other).
"""

from __future__ import annotations

import numpy as np
import pytest

from obscurances import Camera, SSOSettings, codecs, twins
from obscurances.builtin import make
from obscurances.camera import auto_camera
from obscurances.passes import read_gbuffer, read_texture
from obscurances.scene import MeshPart, Scene
from obscurances.settings import BANDS, combine_constants, composite_constants

from .conftest import assert_images_close

SIZE = (96, 72)
ATOL = 1e-4
FRACTION = 0.005


def _render(renderer, scene, settings, camera=None, size=SIZE):
    camera = (camera or auto_camera(scene.bounds, aspect=size[0] / size[1])).with_clip_planes(
        scene.bounds
    )
    renderer.set_scene(scene)
    renderer.render(camera, settings, size)
    return renderer.read_maps(settings), camera


def _band(maps, b):
    return np.concatenate([getattr(maps, f"{b}_rgb"), getattr(maps, b)[..., None]], axis=-1)


def _sources(renderer, maps, settings, raw=False):
    """Per band, the G-buffer (full or downsampled, read back from the GPU) it was computed on,
    and the band map at that size: as the combination read it (after the band's filter), or
    ``raw`` as the obscurance pass wrote it."""
    out = {}
    for b in BANDS:
        k = settings.band(b).resolution if settings.band(b).enabled else 1
        if k == 1:
            g = {
                "position": maps.position,
                "normal": maps.normal,
                "albedo": maps.albedo,
                "mask": maps.mask,
            }
        else:
            g = read_gbuffer(renderer.levels[k])
        texture = renderer.bands[b].output if raw else renderer.band_maps[b]
        out[b] = (g, read_texture(texture))
    return out


@pytest.fixture(scope="module")
def default_scene():
    return make("default")


@pytest.mark.parametrize("transfer", ["sqrt", "linear", "exp", "ao"])
@pytest.mark.parametrize("estimator", ["paper", "hemisphere"])
def test_obscurance_bands_match_reference(renderer, default_scene, transfer, estimator):
    # The screen estimators' bands, the low one too (the scene's low band: tests/test_voxels.py).
    settings = SSOSettings(transfer=transfer, estimator=estimator, seed=3, low_source="screen")
    settings = settings.validate()
    _check_bands(renderer, default_scene, settings, f"{transfer}_{estimator}")


@pytest.mark.parametrize("pattern", ["tile", "hash", "ign"])
@pytest.mark.parametrize("seed", [0, 7])
def test_obscurance_bands_match_reference_for_every_pattern(renderer, default_scene, pattern, seed):
    # The integer hashes are bit-exact twins; only cos and sin of the angle may differ by an
    # ulp, so the tolerance stays that of the tile pattern.
    settings = SSOSettings(pattern=pattern, seed=seed, estimator="hemisphere", low_source="screen")
    settings = settings.validate()
    _check_bands(renderer, default_scene, settings, f"{pattern}_{seed}")


def _check_bands(renderer, scene, settings, name):
    maps, _ = _render(renderer, scene, settings)
    assert maps.mask.mean() > 0.3
    for b, (g, gpu) in _sources(renderer, maps, settings, raw=True).items():
        ref = twins.obscurance(
            g["position"], g["normal"], g["albedo"], g["mask"], renderer.constants[b]
        )
        assert (gpu[g["mask"]] < 0.999).any(), f"{b} band sees no occlusion at all"
        assert_images_close(f"obscurance_{b}_{name}", gpu, ref, ATOL, FRACTION)


@pytest.mark.parametrize("k", [2, 3, 4])
def test_downsample_matches_reference(renderer, default_scene, k):
    settings = SSOSettings().replace_band("low", resolution=k).replace_band("mid", resolution=1)
    maps, _ = _render(renderer, default_scene, settings, size=(97, 71))  # not multiples of k
    ref = twins.downsample(maps.position, maps.normal, maps.albedo, maps.mask, k)
    level = read_gbuffer(renderer.levels[k])
    assert level["mask"].shape == ref["mask"].shape == (-(-71 // k), -(-97 // k))
    assert np.array_equal(level["mask"], ref["mask"])
    for name in ("position", "normal", "albedo"):
        assert_images_close(f"downsample_{k}_{name}", level[name], ref[name], 0.0)


@pytest.mark.parametrize("combine", ["product", "min", "mean"])
def test_combine_and_composite_match_reference(renderer, default_scene, combine):
    settings = SSOSettings(combine=combine).replace_band("low", weight=2.0)
    settings = settings.replace_band("mid", enabled=combine != "min").validate()
    maps, _ = _render(renderer, default_scene, settings)
    sources = _sources(renderer, maps, settings)
    focal = maps.projection[1, 1] * SIZE[1] / 2
    comb, full = twins.combine(
        {b: v[1] for b, v in sources.items()},
        combine_constants(settings, focal),
        {b: v[0] for b, v in sources.items()},
        maps.position,
        maps.normal,
        maps.mask,
    )
    # The upsampling weights go through exp and pow, which llvmpipe approximates: 1e-4.
    gpu = np.dstack([maps.obscurance_rgb, maps.obscurance])
    assert_images_close(f"combine_{combine}", gpu, comb, 1e-4, FRACTION)
    for b in BANDS:
        assert_images_close(f"upsampled_{b}_{combine}", _band(maps, b), full[b], 1e-4, FRACTION)
    final = twins.composite(
        maps.normal, maps.albedo, maps.mask, maps.obscurance_rgb, composite_constants(settings)
    )
    assert_images_close(f"composite_{combine}", maps.final, final, 1e-5)


def test_disabled_band_is_open(renderer, default_scene):
    settings = SSOSettings().replace_band("low", enabled=False)
    maps, _ = _render(renderer, default_scene, settings)
    assert np.all(maps.low == 1.0)
    assert np.allclose(maps.obscurance, maps.mid * maps.high, atol=1e-6)


@pytest.mark.parametrize("name", ["cornell", "bump", "redwall"])
@pytest.mark.parametrize("smooth", [False, True])
def test_gbuffer_matches_reference_rasteriser(renderer, name, smooth):
    scene = make(name)
    settings = SSOSettings(smooth_normals=smooth)
    maps, camera = _render(renderer, scene, settings)
    ref = twins.gbuffer(scene, camera, SIZE, smooth_normals=smooth)
    agree = ref["mask"] == maps.mask
    assert agree.mean() > 0.99, f"coverage agrees on only {agree.mean():.2%} of pixels"
    both = ref["mask"] & maps.mask
    # Positions are fp32 interpolations of the same plane; both sides store normals octahedral
    # in fp16 and albedo in 8 bits (a rounding boundary apart, one code step: the 1 % allowed).
    extent = np.abs(maps.position[both]).max()
    assert_images_close(
        f"gbuffer_position_{name}", maps.position, ref["position"], 2e-4 * extent, 0.01, both
    )
    assert_images_close(
        f"gbuffer_normal_{name}_{smooth}", maps.normal, ref["normal"], 2e-3, 0.01, both
    )
    assert_images_close(f"gbuffer_albedo_{name}", maps.albedo, ref["albedo"], 2e-3, 0.01, both)


def test_albedo_code_keeps_8_bits_and_marks_surfaces():
    codes = np.arange(256, dtype=np.float32) / 255
    grey = np.repeat((codes * codes)[:, None], 3, axis=1)  # every decodable level, per channel
    assert np.array_equal(codecs.decode_albedo(codecs.encode_albedo(grey)), grey)
    rng = np.random.default_rng(0)
    albedo = rng.random((1000, 3), np.float32)
    code = codecs.encode_albedo(albedo)
    assert code.min() >= 1.0 and np.array_equal(code, np.round(code))  # w > 0: a surface
    step = 2 * np.sqrt(albedo) / 255 + 1 / 255**2  # one code step at a, and the lowest step
    assert np.all(np.abs(codecs.decode_albedo(code) - albedo) <= step / 2 + 1e-7)
    outside = np.array([[-0.5, 1.5, 2.0]], np.float32)
    assert np.array_equal(codecs.decode_albedo(codecs.encode_albedo(outside)), [[0, 1, 1]])


def test_octahedral_normal_code_round_trips_at_fp16():
    rng = np.random.default_rng(1)
    n = rng.normal(size=(5000, 3)).astype(np.float32)
    n = np.concatenate([n, np.eye(3, dtype=np.float32), -np.eye(3, dtype=np.float32)])
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    exact = codecs.decode_normal(codecs.encode_normal(n))
    assert np.abs(exact - n).max() < 1e-6
    stored = codecs.decode_normal(codecs.encode_normal(n).astype(np.float16))
    assert np.abs(stored - n).max() < 1e-3  # what the RG16F target keeps
    assert np.array_equal(stored[-6:], n[-6:])  # the axes are exact


def test_gbuffer_upload_and_read_back_are_the_codes(renderer):
    # A user's G-buffer (compute_obscurances) goes through the same encodings as a drawn one.
    rng = np.random.default_rng(2)
    h, w = 6, 5
    mask = rng.random((h, w)) > 0.3
    position = rng.normal(size=(h, w, 3)).astype(np.float32) * mask[..., None]
    normal = rng.normal(size=(h, w, 3)).astype(np.float32)
    normal /= np.linalg.norm(normal, axis=2, keepdims=True)
    albedo = rng.random((h, w, 3), np.float32)
    renderer.gbuffer.upload(position, normal, albedo, mask)
    g = read_gbuffer(renderer.gbuffer)
    assert np.array_equal(g["mask"], mask)
    assert np.array_equal(g["position"], position)
    stored_albedo = codecs.decode_albedo(codecs.encode_albedo(albedo))
    assert np.array_equal(g["albedo"][mask], stored_albedo[mask])
    stored_normal = codecs.decode_normal(codecs.encode_normal(normal).astype(np.float16))
    assert np.abs(g["normal"][mask] - stored_normal[mask]).max() < 1e-6
    assert not g["albedo"][~mask].any() and not g["normal"][~mask].any()


@pytest.mark.parametrize("name", ["cornell", "default"])
def test_back_face_culling_matches_reference_rasteriser(renderer, name):
    scene = make(name)
    settings = SSOSettings(cull_back_faces=True)
    maps, camera = _render(renderer, scene, settings)
    ref = twins.gbuffer(scene, camera, SIZE, cull_back_faces=True)
    agree = ref["mask"] == maps.mask
    assert agree.mean() > 0.99, f"coverage agrees on only {agree.mean():.2%} of pixels"
    both = ref["mask"] & maps.mask
    extent = np.abs(maps.position[both]).max()
    assert_images_close(
        f"culled_position_{name}", maps.position, ref["position"], 2e-4 * extent, 0.01, both
    )


def test_back_face_culling_drops_only_what_faces_away(renderer):
    # One quad, counter-clockwise seen from +z: seen from behind it is there only when two-sided.
    pos = np.array([[-1, -1, 0], [1, -1, 0], [1, 1, 0], [-1, 1, 0]], np.float32)
    scene = Scene([MeshPart(pos, [[0, 1, 2], [0, 2, 3]])], "quad").validate()
    for eye, culled_coverage in (((0, 0, 3), True), ((0, 0, -3), False)):
        camera = Camera(eye, (0, 0, 0), fov=40)
        two_sided, _ = _render(renderer, scene, SSOSettings(), camera)
        culled, _ = _render(renderer, scene, SSOSettings(cull_back_faces=True), camera)
        assert two_sided.mask.mean() > 0.2
        if culled_coverage:
            assert np.array_equal(culled.mask, two_sided.mask)
            assert np.array_equal(culled.position, two_sided.position)
        else:
            assert not culled.mask.any()


def test_gbuffer_textures_and_vertex_colours(renderer):
    # A quad with a 2x2 sRGB texture and per-vertex colours, seen head-on.
    tex = np.array(
        [[[255, 0, 0, 255], [0, 255, 0, 255]], [[0, 0, 255, 255], [255, 255, 255, 255]]], np.uint8
    )
    pos = np.array([[-1, -1, 0], [1, -1, 0], [1, 1, 0], [-1, 1, 0]], np.float32)
    part = MeshPart(
        pos,
        [[0, 1, 2], [0, 2, 3]],
        base_color=[1.0, 1.0, 1.0],
        colors=np.array([[1, 1, 1], [1, 1, 1], [0.5, 0.5, 0.5], [0.5, 0.5, 0.5]]),
        uvs=np.array([[0, 0], [1, 0], [1, 1], [0, 1]]),
        texture=tex,
    )
    scene = Scene([part], "textured").validate()
    camera = Camera((0, 0, 3), (0, 0, 0), fov=40)
    maps, camera = _render(renderer, scene, SSOSettings(), camera)
    ref = twins.gbuffer(scene, camera, SIZE)
    both = ref["mask"] & maps.mask
    # Bilinear at level 0 vs the GPU's trilinear: the quad is magnified, so both read level 0.
    assert_images_close("gbuffer_textured", maps.albedo, ref["albedo"], 2e-2, 0.02, both)
    # Orientation: uv (0, 0) is the image's bottom-left texel (blue), at the quad's lower left.
    h, w = maps.mask.shape
    lower_left = maps.albedo[int(h * 0.7), int(w * 0.4)]
    assert lower_left[2] > 0.3 > lower_left[0]


def test_upsampling_keeps_a_silhouette_from_leaking_onto_the_wall_behind(renderer):
    # A wall at z = 0 and, 2 units in front, an L whose crease is dark; every band's reach is
    # under 2, so the wall is open everywhere. Upsampled to full size, the wall pixels beside the
    # silhouette must stay open even where their 2x2 band texels all lie on the L.
    def quad(c):
        return MeshPart(np.array(c, np.float32), [[0, 1, 2], [0, 2, 3]])

    scene = Scene(
        [
            quad([(-6, -4.5, 0), (6, -4.5, 0), (6, 4.5, 0), (-6, 4.5, 0)]),
            quad([(-1, -0.5, 3), (1, -0.5, 3), (1, -0.5, 2), (-1, -0.5, 2)]),
            quad([(-1, -0.5, 2), (1, -0.5, 2), (1, 0.5, 2), (-1, 0.5, 2)]),
        ],
        "L",
    ).validate()
    settings = SSOSettings()
    for b, reach in (("low", 1.0), ("mid", 0.4), ("high", 0.15)):
        settings = settings.replace_band(b, dmax_abs=reach)
    maps, _ = _render(
        renderer, scene, settings, Camera((0, 1.2, 7), (0, 0, 1.5), fov=45), size=(160, 120)
    )
    inv = np.linalg.inv(maps.view.astype(np.float64))
    z = (maps.position.astype(np.float64) @ inv[:3, :3].T + inv[:3, 3])[..., 2]
    wall, near = maps.mask & (np.abs(z) < 1e-3), maps.mask & (z > 1.0)
    ring = np.zeros_like(near)
    for dy in range(-6, 7):  # wall pixels within 6 pixels (1.5 low-band texels) of the L
        for dx in range(-6, 7):
            ring |= np.roll(np.roll(near, dy, 0), dx, 1)
    ring &= wall
    assert ring.sum() > 100 and (maps.low[near] < 0.95).any()
    for b in ("low", "mid"):
        assert getattr(maps, b)[ring].min() == 1.0, b
