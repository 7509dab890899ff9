"""The ray-traced reference (obscurances.trace) against closed forms and quadrature.

Monte Carlo tolerances: every traced value is a mean of per-ray values v in [0, 1]; the tests
compute Var v by quadrature too and accept 4 standard errors, sqrt(Var v / rays) × 4, plus 1e-6 for
the quadrature and float32 distances.
"""

from __future__ import annotations

import argparse
import math
import sys

import numpy as np
import pytest
from scipy import integrate

from obscurances import builtin, render_scene
from obscurances.cli import reference as reference_command
from obscurances.compare import compare_maps
from obscurances.errors import ObscuranceError, SettingsError
from obscurances.scene import MeshPart, Scene
from obscurances.settings import SSOSettings, Transfer, band_constants
from obscurances.trace import (
    CHUNK_PIXELS,
    SceneTracer,
    cosine_directions,
    heightfield_faces,
    sample_texture,
    trace_points,
    trace_reference,
    write_reference,
)

L = 1000.0  # "very large": far beyond every reach used here


def _quad(p0, u, v) -> tuple[np.ndarray, np.ndarray]:
    p0, u, v = (np.asarray(a, np.float64) for a in (p0, u, v))
    pos = np.array([p0, p0 + u, p0 + u + v, p0 + v])
    return pos, np.array([[0, 1, 2], [0, 2, 3]])


def _part(quad, color=(1.0, 1.0, 1.0), name="part", **kw) -> MeshPart:
    return MeshPart(quad[0], quad[1], base_color=color, name=name, **kw)


def _settings(transfer="sqrt", low=1.0, mid=0.5, high=0.2, **kw) -> SSOSettings:
    s = SSOSettings(transfer=transfer, **kw)
    for band, d in (("low", low), ("mid", mid), ("high", high)):
        s = s.replace_band(band, dmax_abs=d)
    return s


def _floor_and_wall(x0: float, wall_color=(1.0, 1.0, 1.0)) -> Scene:
    """Floor y = 0 (the points' surface) and a wall z = -x0 facing +z, both 2L wide."""
    floor = _part(_quad((-L, 0, -x0), (0, 0, 2 * L), (2 * L, 0, 0)), name="floor")
    wall = _part(_quad((-L, -L, -x0), (2 * L, 0, 0), (0, 2 * L, 0)), wall_color, name="wall")
    return Scene([floor, wall], name="floor-wall").validate()


def _wall_moments(x0: float, dmax: float, rho) -> tuple[float, float, float]:
    """Cosine-weighted E[v], E[v²] and E[ρ · hit] for a floor point x0 from the wall.

    Direction (sinθ cosφ, cosθ, sinθ sinφ) hits the wall at d = x0 / (sinθ s), s = −sinφ > 0;
    inside d_max when sinθ > x0 / (d_max s).
    """
    if x0 >= dmax:
        return 1.0, 1.0, 0.0
    phi_lo = math.pi + math.asin(x0 / dmax)
    phi_hi = 2 * math.pi - math.asin(x0 / dmax)

    def th0(phi):
        return math.asin(min(1.0, x0 / (dmax * -math.sin(phi))))

    def integral(g):
        def f(theta, phi):
            d = x0 / (math.sin(theta) * -math.sin(phi))
            return g(rho(d / dmax)) * math.cos(theta) * math.sin(theta) / math.pi

        return integrate.dblquad(f, phi_lo, phi_hi, th0, math.pi / 2, epsabs=1e-10, epsrel=1e-9)[0]

    mean = 1.0 - integral(lambda r: 1.0 - r)
    second = 1.0 - integral(lambda r: 1.0 - r * r)
    hit_rho = integral(lambda r: r)
    return mean, second, hit_rho


RHO = {"sqrt": math.sqrt, "ao": lambda x: 0.0, "linear": lambda x: x}


def _tolerance(mean: float, second: float, rays: int) -> float:
    return 4.0 * math.sqrt(max(second - mean * mean, 0.0) / rays) + 1e-6


def _floor_points(count: int) -> tuple[np.ndarray, np.ndarray]:
    """Points on the floor along z = 0 (x0 in front of the wall at z = −x0), normal +y."""
    pts = np.c_[np.linspace(-1.0, 1.0, count), np.zeros(count), np.zeros(count)]
    return pts, np.tile([0.0, 1.0, 0.0], (count, 1))


# The floor-and-wall scenes are 2000 units wide, so the default offset (1e-4 of the diagonal)
# would be 0.35; the floor is exactly y = 0 here, so a tiny explicit offset suffices.
EPS = 1e-5


# ----------------------------------------------------------------------------------------------
def test_open_plane_is_exactly_one():
    plane = Scene([_part(_quad((-2, -2, 0), (4, 0, 0), (0, 4, 0)))]).validate()
    pts = np.random.default_rng(0).uniform(-1.5, 1.5, (100, 3)) * [1, 1, 0]
    r = trace_points(plane, pts, np.tile([0, 0, 1.0], (100, 1)), _settings(), spp=64)
    for b in ("low", "mid", "high"):
        assert np.all(r.bands[b] == 1.0)
        assert np.all(r.bands_rgb[b] == 1.0)
    assert r.rays == 100 * 64


@pytest.mark.parametrize("transfer", ["ao", "sqrt"])
def test_floor_point_near_a_wall_matches_quadrature(transfer):
    x0, spp, count = 0.3, 256, 256
    scene = _floor_and_wall(x0)
    pts, nrm = _floor_points(count)
    s = _settings(transfer, low=1.0, mid=0.5, high=0.2)
    r = trace_points(scene, pts, nrm, s, spp=spp, seed=3, offsets=EPS)
    for band, dmax in (("low", 1.0), ("mid", 0.5)):
        mean, second, _ = _wall_moments(x0, dmax, RHO[transfer])
        tol = _tolerance(mean, second, spp * count)
        got = float(r.bands[band].astype(np.float64).mean())
        assert abs(got - mean) < tol, (band, got, mean, tol)
        assert 0.0 < mean < 1.0
    # The wall is beyond the high band's reach (0.3 > 0.2): exactly open, whatever the rays.
    assert np.all(r.bands["high"] == 1.0)


def test_colour_bleeding_matches_quadrature_and_the_sso_rule():
    x0, spp, count = 0.25, 256, 256
    red = (0.8, 0.05, 0.05)
    scene = _floor_and_wall(x0, wall_color=red)
    pts, nrm = _floor_points(count)
    _, _, expected = _wall_moments(x0, 1.0, math.sqrt)
    for normalize, bleeding in ((False, 1.0), (True, 0.5)):
        s = _settings("sqrt", normalize_bleeding=normalize, bleeding=bleeding)
        r = trace_points(scene, pts, nrm, s, spp=spp, seed=5, offsets=EPS)
        scale = band_constants(s, "low", scene.diagonal, 1.0, 1, scene.mean_albedo).albedo_scale
        c = (1.0 - bleeding) + np.asarray(red) * scale[:3] * bleeding  # mix(1, R·scale, β)
        w = r.bands["low"].astype(np.float64)
        rgb = r.bands_rgb["low"].astype(np.float64)
        # Same rays: W − C_c = (1 − c_c) H with H = mean of ρ over the hits, for every channel.
        hit_rho = (w - rgb[:, 1]) / (1.0 - c[1])  # green: the best-conditioned channel
        np.testing.assert_allclose(w[:, None] - rgb, np.outer(hit_rho, 1.0 - c), atol=2e-5)
        # H ≤ 1 per ray, so Var ≤ H − H²: the tolerance uses that bound.
        assert abs(hit_rho.mean() - expected) < _tolerance(expected, expected, spp * count)
        if not normalize:
            assert np.all(rgb[:, 0] > rgb[:, 1])  # red bleeds onto the floor


def _cube(a: float) -> Scene:
    parts = []
    for axis in range(3):
        for sign in (-1.0, 1.0):
            u = np.zeros(3)
            v = np.zeros(3)
            u[(axis + 1) % 3] = 2 * a
            v[(axis + 2) % 3] = 2 * a
            p0 = -(u + v) / 2
            p0[axis] = sign * a
            parts.append(_part(_quad(p0, u, v), name=f"side{axis}{sign:+.0f}"))
    return Scene(parts, name="cube").validate()


def _cube_centre_moments(a: float, dmax: float, rho) -> tuple[float, float]:
    """E[v], E[v²] at the centre of a cube of half-size a, normal +y, by 8-fold symmetry."""

    def value(theta, phi):
        # In φ ∈ [0, π/4], |ω_x| ≥ |ω_z|: the exit face is +x or +y.
        d = a / max(math.sin(theta) * math.cos(phi), math.cos(theta))
        return rho(d / dmax) if d < dmax else 1.0

    def inner(phi, power):
        split = [math.atan(1.0 / math.cos(phi))]
        for k in (math.cos(phi), None):  # where d = d_max on each face, if inside the hemisphere
            x = a / dmax
            if k is None:
                split.append(math.acos(min(1.0, x)))
            elif x / k < 1:
                split.append(math.asin(x / k))

        def f(theta):
            return value(theta, phi) ** power * math.cos(theta) * math.sin(theta)

        pts = sorted(p for p in split if 0 < p < math.pi / 2)
        return integrate.quad(f, 0, math.pi / 2, points=pts, limit=200, epsabs=1e-11)[0]

    out = []
    for power in (1, 2):
        total = integrate.quad(inner, 0, math.pi / 4, args=(power,), limit=200, epsabs=1e-10)[0]
        out.append(8.0 * total / math.pi)
    return out[0], out[1]


def test_closed_cube_centre():
    a, spp, count = 0.4, 256, 64
    scene = _cube(a)
    pts = np.zeros((count, 3))
    nrm = np.tile([0.0, 1.0, 0.0], (count, 1))
    # low 0.6 ∈ (a, a√3): partly inside; mid 0.35 < a: every hit is beyond the reach.
    s = _settings("sqrt", low=0.6, mid=0.35, high=0.1)
    r = trace_points(scene, pts, nrm, s, spp=spp, seed=1, offsets=np.zeros(count))
    assert np.all(r.bands["mid"] == 1.0) and np.all(r.bands["high"] == 1.0)
    mean, second = _cube_centre_moments(a, 0.6, math.sqrt)
    got = float(r.bands["low"].astype(np.float64).mean())
    assert abs(got - mean) < _tolerance(mean, second, spp * count), (got, mean)
    assert mean < 1.0


def test_closed_sphere_centre_is_rho_of_the_radius():
    import trimesh

    radius = 0.5
    ico = trimesh.creation.icosphere(subdivisions=4, radius=radius)  # 5120 triangles
    scene = Scene([MeshPart(ico.vertices, ico.faces)], name="sphere").validate()
    pts = np.zeros((16, 3))
    nrm = np.random.default_rng(2).normal(size=(16, 3))
    s = _settings("sqrt", low=2.0, mid=0.8, high=0.3)
    r = trace_points(scene, pts, nrm, s, spp=64, offsets=0.0)
    # Flat facets sit at most 1 − cos(facet half-angle) ≈ 7e-4 of the radius inside the sphere,
    # so ρ = √(d / d_max) is at most 3.5e-4 (relative) below √(r / d_max), ray by ray.
    np.testing.assert_allclose(r.bands["low"], math.sqrt(radius / 2.0), atol=5e-4)
    np.testing.assert_allclose(r.bands["mid"], math.sqrt(radius / 0.8), atol=5e-4)
    assert np.all(r.bands["high"] == 1.0)
    s = _settings("ao", low=2.0, mid=0.8, high=0.3)
    ao = trace_points(scene, pts, nrm, s, spp=64, offsets=0.0)
    assert np.all(ao.bands["low"] == 0.0) and np.all(ao.bands["high"] == 1.0)


def test_cosine_directions_are_cosine_distributed():
    n = np.random.default_rng(0).normal(size=(64, 3))
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    xi = np.random.default_rng(1).random((64, 4096, 2), dtype=np.float32)
    d = cosine_directions(n, xi)
    np.testing.assert_allclose(np.linalg.norm(d, axis=2), 1.0, atol=1e-5)
    cos = np.einsum("nsk,nk->ns", d, n)
    assert cos.min() >= -1e-6
    # Under pdf cos θ / π: E[cos θ] = 2/3 and E[cos² θ] = 1/2.
    assert abs(cos.mean() - 2 / 3) < 4 * math.sqrt((0.5 - 4 / 9) / cos.size)
    assert abs((cos**2).mean() - 0.5) < 0.003


def test_error_falls_as_one_over_sqrt_spp():
    # 12 distances from the wall (at z = 0), 128 floor points each; the truth at every point is
    # the quadrature value, so RMSE² = mean Var / spp exactly and each 4× in spp halves the RMSE.
    # Over 30 seeds the ratios came out 2.00 ± 0.10 (at 64 points per distance): the bounds are
    # more than 4 standard deviations wide.
    scene = _floor_and_wall(0.0)
    xs = np.linspace(0.05, 0.9, 12)
    per = 128
    truth = np.repeat([_wall_moments(x, 1.0, math.sqrt)[0] for x in xs], per)
    count = truth.size
    pts = np.c_[np.tile(np.linspace(-1, 1, per), xs.size), np.zeros(count), np.repeat(xs, per)]
    nrm = np.tile([0.0, 1.0, 0.0], (count, 1))
    s = _settings("sqrt")
    rmse = []
    for k, spp in enumerate((16, 64, 256)):
        est = trace_points(scene, pts, nrm, s, spp=spp, seed=10 + k, offsets=EPS).bands["low"]
        rmse.append(float(np.sqrt(np.mean((est - truth) ** 2))))
    ratios = [rmse[0] / rmse[1], rmse[1] / rmse[2]]
    for ratio in ratios:
        assert 1.6 < ratio < 2.4, (rmse, ratios)
    assert 3.4 < rmse[0] / rmse[2] < 4.7, rmse


def test_deterministic_and_independent_of_threads():
    scene = builtin.make("default")
    rng = np.random.default_rng(4)
    count = 3 * CHUNK_PIXELS + 17  # several chunks, a partial one last
    pts = np.c_[rng.uniform(-2.5, 2.5, count), np.zeros(count), rng.uniform(-2, 2, count)]
    nrm = np.tile([0.0, 1.0, 0.0], (count, 1))
    s = SSOSettings()
    tracer = SceneTracer(scene)
    a = trace_points(tracer, pts, nrm, s, spp=16, seed=7, threads=1)
    b = trace_points(tracer, pts, nrm, s, spp=16, seed=7, threads=2)
    c = trace_points(tracer, pts, nrm, s, spp=16, seed=8, threads=2)
    for band in ("low", "mid", "high"):
        np.testing.assert_array_equal(a.bands[band], b.bands[band])
        np.testing.assert_array_equal(a.bands_rgb[band], b.bands_rgb[band])
    assert not np.array_equal(a.bands["low"], c.bands["low"])


def _bilinear_by_hand(texture: np.ndarray, uv: np.ndarray) -> np.ndarray:
    """GL's bilinear lookup, written out independently: the whole image decoded from sRGB first,
    row 0 at the top is v = 1, repeat wrap, texel centres at +0.5."""
    from obscurances.color import srgb_to_linear

    lin = srgb_to_linear(texture[::-1, :, :3] / 255.0)
    th, tw = lin.shape[:2]
    x, y = uv[:, 0] * tw - 0.5, uv[:, 1] * th - 0.5
    x0, y0 = np.floor(x).astype(int), np.floor(y).astype(int)
    fx, fy = (x - x0)[:, None], (y - y0)[:, None]

    def at(yy, xx):
        return lin[yy % th, xx % tw]

    top = at(y0, x0) * (1 - fx) + at(y0, x0 + 1) * fx
    return top * (1 - fy) + (at(y0 + 1, x0) * (1 - fx) + at(y0 + 1, x0 + 1) * fx) * fy


def test_sample_texture_is_gls_bilinear_lookup():
    rng = np.random.default_rng(0)
    tex = rng.integers(0, 256, (5, 7, 4), dtype=np.uint8)
    uv = rng.uniform(-1.5, 2.5, (500, 2))
    np.testing.assert_allclose(
        sample_texture(tex, uv), _bilinear_by_hand(tex, uv), rtol=1e-5, atol=1e-6
    )


def test_hit_colour_is_base_times_vertex_colour_times_texture():
    pos, faces = _quad((0, 0, 0), (1, 0, 0), (0, 1, 0))
    colors = np.array([[1, 0.5, 0.25], [0.5, 1, 0.5], [0.25, 0.5, 1], [1, 1, 1]], np.float32)
    uvs = np.array([[0, 0], [1, 0], [1, 1], [0, 1]], np.float32)
    tex = np.random.default_rng(1).integers(0, 256, (4, 4, 4), dtype=np.uint8)
    part = MeshPart(pos, faces, base_color=(0.9, 0.8, 0.7), colors=colors, uvs=uvs, texture=tex)
    plain = _part(_quad((0, 0, -1), (1, 0, 0), (0, 1, 0)), (0.2, 0.3, 0.4))
    tracer = SceneTracer(Scene([part, plain]).validate())
    prim = np.array([0, 1, 1, 2, 3])
    u = np.array([0.2, 0.1, 0.5, 0.3, 0.0], np.float32)
    v = np.array([0.3, 0.6, 0.25, 0.3, 0.9], np.float32)
    got = tracer.colors(prim, u, v)
    w = np.c_[1 - u - v, u, v]
    for i in range(3):
        f = faces[prim[i]]
        expected = (
            part.base_color * (w[i] @ colors[f]) * _bilinear_by_hand(tex, (w[i] @ uvs[f])[None])[0]
        )
        np.testing.assert_allclose(got[i], expected, rtol=1e-5)
    np.testing.assert_allclose(got[3:], [[0.2, 0.3, 0.4]] * 2)


def test_heightfield_faces_skip_silhouettes():
    h, w = 6, 8
    ys, xs = np.mgrid[0:h, 0:w].astype(np.float64)
    depth = np.where(xs < 4, 2.0, 4.0)  # a depth step between columns 3 and 4
    pos = np.stack([xs * 0.01 * depth, -ys * 0.01 * depth, -depth], axis=-1)
    mask = np.ones((h, w), bool)
    flat = heightfield_faces(pos, np.full((h, w), 2.0), mask)
    assert flat.shape == (2 * (h - 1) * (w - 1), 3)
    stepped = heightfield_faces(pos, depth, mask)
    assert stepped.shape == (2 * (h - 1) * (w - 2), 3)  # the blocks across the step are dropped
    mask[2, 2] = False
    assert heightfield_faces(pos, depth, mask).shape[0] < stepped.shape[0]


def test_spp_below_one_and_missing_embreex_are_user_errors(monkeypatch):
    plane = Scene([_part(_quad((-2, -2, 0), (4, 0, 0), (0, 4, 0)))]).validate()
    with pytest.raises(SettingsError, match="--spp"):
        trace_points(plane, np.zeros((1, 3)), [[0, 0, 1.0]], _settings(), spp=0)
    monkeypatch.setitem(sys.modules, "embreex", None)
    with pytest.raises(ObscuranceError, match=r"pip install 'obscurances\[reference\]'"):
        SceneTracer(plane)


# ----------------------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def crease_frames(_renderer):
    scene = builtin.make("crease")
    s = SSOSettings()
    maps = render_scene(scene, size=(64, 48), settings=s, renderer=_renderer)
    ref = trace_reference(scene, maps, s, spp=32, seed=1)
    hf = trace_reference(scene, maps, s, spp=32, seed=1, heightfield=True)
    return scene, maps, ref, hf


def _crease_distance(maps) -> np.ndarray:
    """World distance of each covered pixel to the crease line (y = 0, z = 0)."""
    inv = np.linalg.inv(maps.view.astype(np.float64))
    p = maps.position.astype(np.float64) @ inv[:3, :3].T + inv[:3, 3]
    return np.maximum(np.abs(p[:, :, 1]), np.abs(p[:, :, 2]))  # on one plane: the other coordinate


@pytest.mark.parametrize("which", ["scene", "heightfield"])
def test_end_to_end_crease_reference(crease_frames, which):
    _, maps, ref, hf = crease_frames
    r = ref if which == "scene" else hf
    m = r.maps
    assert r.heightfield == (which == "heightfield") and r.spp == 32
    assert m.obscurance.shape == maps.mask.shape and m.final.shape == (48, 64, 3)
    np.testing.assert_array_equal(m.position, maps.position)
    cover = maps.mask
    for name in ("low", "mid", "high", "obscurance"):
        v = getattr(m, name)
        assert np.all(v[cover] <= 1.0) and np.all(v[cover] >= 0.0)
        assert np.all(v[~cover] == 1.0)
    dist = _crease_distance(maps)[cover]
    o = m.obscurance[cover]
    near, far = o[dist < 0.15], o[dist > 1.5]
    assert near.size > 10 and far.size > 10
    assert near.mean() < far.mean() - 0.1
    assert far.mean() > 0.85


def test_reference_files_round_trip_and_compare(crease_frames, tmp_path):
    _, maps, ref, _ = crease_frames
    paths = write_reference(ref, tmp_path / "ref")
    names = {p.name for p in paths}
    assert {"reference.npz", "final.png", "obscurance.png", "panel.png"} <= names
    with np.load(tmp_path / "ref" / "reference.npz") as npz:
        assert int(npz["spp"]) == 32
        assert set(maps.arrays()) <= set(npz.files)
        np.testing.assert_array_equal(npz["obscurance"], ref.maps.obscurance)
    metrics = compare_maps(maps, tmp_path / "ref" / "reference.npz")
    assert metrics["obscurance"]["pixels"] == int(maps.mask.sum())
    # The defaults against a 32-ray trace of the crease: 0.023 measured; 0.05 leaves the trace's
    # own noise room and still fails for a map that ignores the reference (0.5 did not).
    assert 0 <= metrics["obscurance"]["mae"] < 0.05


def test_reference_command(tmp_path, _renderer, capsys):
    parser = argparse.ArgumentParser()
    reference_command.add_parser(parser.add_subparsers(dest="command"))
    out = tmp_path / "r"
    flags = ["crease", "--size", "24x18", "--spp", "4", "--out", str(out), "--seed", "3"]
    args = parser.parse_args(["reference", *flags])
    assert reference_command.run(args) == 0
    assert (out / "reference.npz").is_file() and (out / "panel.png").is_file()
    assert "rays/s" in capsys.readouterr().out
    bad = parser.parse_args(["reference", "crease", "--size", "24x18", "--spp", "0"])
    with pytest.raises(SettingsError, match="--spp"):
        reference_command.run(bad)


def test_transfer_choices_all_trace():
    scene = _floor_and_wall(0.2)
    pts, nrm = _floor_points(8)
    for t in Transfer:
        r = trace_points(scene, pts, nrm, _settings(t.name.lower()), spp=8, offsets=EPS)
        assert np.all(r.bands["low"] <= 1.0) and np.all(r.bands["low"] >= 0.0)
