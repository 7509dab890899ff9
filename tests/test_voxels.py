"""The low band from the scene (``--low-source voxels``, the default where the scene is at hand;
docs/algorithm.md, section 3.3): ``voxelize.*`` against ``twins.voxelize`` (cells and counts),
the persistent grid (a static scene voxelised once, an animation's moving part alone again),
``voxel_obscurance.frag`` with and without its near field against ``twins.voxel_obscurance``,
and what one layer of depth cannot see, against the scene reference
(``trace.trace_reference``): a ceiling above the view, a wall behind the camera, a thin pillar
in front of a corner, a thin wall beside the floor, a moving part's occlusion in the same frame.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from obscurances import Renderer, twins
from obscurances.animation import Animation
from obscurances.builtin import make
from obscurances.camera import Camera, auto_camera
from obscurances.errors import SettingsError
from obscurances.loaders import load_scene
from obscurances.passes import read_gbuffer, read_texture
from obscurances.scene import MeshPart, Scene
from obscurances.settings import SSOSettings, near_constants, voxel_grid
from obscurances.twins.voxelize import voxel_colours, voxel_counts

from .conftest import assert_images_close

SIZE = (64, 48)
# GPU and twin march the same rays in float32; a ray that grazes a cell's corner may take the
# other side on one of them (cos, sin and the DDA's divisions round differently): a few pixels.
ATOL, FRACTION = 1e-4, 0.01


def _voxels(**changes) -> SSOSettings:
    """The voxel low band; without ``voxel_near``, the grid alone (no near field)."""
    changes.setdefault("voxel_near", 0.0)
    return SSOSettings(low_source="voxels", **changes).validate()


def _frame(renderer, scene, settings, camera=None, size=SIZE):
    camera = (camera or auto_camera(scene.bounds, aspect=size[0] / size[1])).with_clip_planes(
        scene.bounds
    )
    renderer.set_scene(scene)
    renderer.render(camera, settings, size)
    return renderer.read_maps(settings)


def _quad(corners, color=(0.8, 0.8, 0.8), name="quad") -> MeshPart:
    """A two-triangle quad, corners counter-clockwise seen from the front."""
    return MeshPart(
        positions=np.asarray(corners, np.float32),
        faces=np.array([[0, 1, 2], [0, 2, 3]], np.uint32),
        base_color=np.asarray(color, np.float32),
        name=name,
    )


def _box(lo, hi, name="box") -> MeshPart:
    (x0, y0, z0), (x1, y1, z1) = lo, hi
    p = np.array(
        [[x, y, z] for x in (x0, x1) for y in (y0, y1) for z in (z0, z1)], np.float32
    )  # index = 4 ix + 2 iy + iz
    faces = [
        [0, 1, 3], [0, 3, 2], [4, 6, 7], [4, 7, 5],  # x faces
        [0, 4, 5], [0, 5, 1], [2, 3, 7], [2, 7, 6],  # y faces
        [0, 2, 6], [0, 6, 4], [1, 5, 7], [1, 7, 3],  # z faces
    ]  # fmt: skip
    return MeshPart(p, np.array(faces, np.uint32), np.full(3, 0.7, np.float32), name=name)


# ------------------------------------------------------------------------------ GPU and twins
@pytest.mark.parametrize("name, resolution", [("default", 24), ("cornell", 32), ("wall", 20)])
def test_voxelize_matches_reference(renderer, name, resolution):
    scene = make(name)
    _frame(renderer, scene, _voxels(voxel_resolution=resolution))
    gpu = renderer.voxelizer.read()
    grid = renderer.voxel_constants
    tris, low, high = twins.scene_triangles(scene)
    occupied, lo, hi = twins.voxelize(tris, low, high, grid)
    assert grid.shape == tuple(voxel_grid(scene.bounds, resolution)[2])
    assert occupied.any() and not occupied.all()
    mine = gpu[..., 3] > 0.5
    # The same cells, but for triangles that only touch a cell's face or edge (a tie that
    # float rounding decides either way on the two sides).
    assert (mine != occupied).sum() <= 0.002 * occupied.sum(), (
        f"{(mine & ~occupied).sum()} cells only on the GPU, {(occupied & ~mine).sum()} only in "
        f"the twin, of {occupied.sum()}"
    )
    # Each cell holds how many triangles touch it: the twin's count, less those ties (which the
    # twin's closed cells count and the GPU's rasterisation may miss; never one more).
    counts, twin = renderer.voxelizer.read_counts(), voxel_counts(tris, grid)
    assert (counts <= twin).all()
    assert (counts != twin).sum() <= 0.03 * occupied.sum()
    assert counts.max() > 1, "no cell is shared: the counts test nothing"
    # Each cell's colour is one of its triangles' (8-bit square-root code: within 1/255).
    both = mine & occupied
    albedo = gpu[..., :3][both]
    tol = 2.0 * np.sqrt(np.maximum(albedo, 1e-4)) / 255.0 + 1e-3
    assert (albedo**2 >= lo[both] - tol).all() and (albedo**2 <= hi[both] + tol).all()
    # And exactly the twin's: the largest packed code of the cell's triangles (imageAtomicMax),
    # wherever the GPU counted the twin's triangles (the same set: it never counts one more).
    codes, textured = voxel_colours(scene, grid)
    same = (counts == twin) & (twin > 0) & ~textured
    assert same.sum() >= 0.97 * occupied.sum()
    gpu_codes = renderer.voxelizer.read_codes()
    wrong = same & (gpu_codes != codes)
    assert not wrong.any(), f"{wrong.sum()} of {same.sum()} cells' colours differ from the twin"
    assert len(np.unique(codes[counts > 1])) > 1, "the shared cells have one colour: no test"


def test_the_grid_and_the_maps_are_the_same_bits_on_every_run(renderer):
    """The grid is a function of the scene alone: the default scene (9022 triangles of 10
    colours, a vertex-coloured part among them, many sharing cells across dominant axes, so
    that llvmpipe's threads draw them in varying order) made afresh four times, three in one
    renderer (``invalidate``) and once in a fresh one, gives the same colours and counts in
    every cell and the same low_rgb, obscurance_rgb and final, bit for bit. With an imageStore
    (the last writer's colour) about 200 of the 128-cell grid's cells differed between runs."""
    scene = make("default")
    settings = SSOSettings(voxel_resolution=128).validate()
    size = (96, 72)
    camera = auto_camera(scene.bounds, aspect=size[0] / size[1]).with_clip_planes(scene.bounds)

    def run(r):
        r.set_scene(scene)
        r.voxelizer.invalidate()
        r.render(camera, settings, size)
        assert r.voxelizer.triangles_added == sum(len(p.faces) for p in scene.parts)
        m = r.read_maps(settings)
        grid = r.voxelizer.read(), r.voxelizer.read_counts().copy()
        return grid, (m.low_rgb, m.obscurance_rgb, m.final)

    first_grid, first_maps = run(renderer)
    assert (first_grid[1] > 1).sum() > 1000, "too few shared cells to test the order"
    fresh = Renderer(renderer.ctx)
    try:
        runs = [run(renderer), run(renderer), run(fresh), run(renderer)]
    finally:
        fresh.release()
    for i, (grid, maps) in enumerate(runs):
        differ = (grid[0] != first_grid[0]).any(axis=-1)
        assert not differ.any(), f"run {i + 1}: {differ.sum()} cells' colours differ"
        np.testing.assert_array_equal(grid[1], first_grid[1], f"run {i + 1}: counts")
        names = ("low_rgb", "obscurance_rgb", "final")
        for name, a, b in zip(names, maps, first_maps, strict=True):
            np.testing.assert_array_equal(a, b, f"run {i + 1}: {name}")


@pytest.mark.parametrize(
    "name, settings",
    [
        ("ign_sqrt", _voxels(voxel_resolution=32)),
        ("hash_linear", _voxels(voxel_resolution=24, pattern="hash", transfer="linear", seed=5)),
        (
            "tile_exp_cone",
            _voxels(voxel_resolution=40, pattern="tile", transfer="exp").replace_band(
                "low", angle=60.0, samples=7, dmax=0.4
            ),
        ),
        ("split_default", _voxels(voxel_resolution=32, voxel_near=0.2)),
        ("split_far", _voxels(voxel_resolution=24, voxel_near=0.5, transfer="linear", seed=3)),
    ],
)
def test_voxel_low_band_matches_reference(renderer, name, settings):
    """The grid's trace, and with ``voxel_near`` the near/far split: the far field from
    ``far_start`` cells on, times the near field (the GPU's own, itself held to
    ``twins.horizon`` at the near constants)."""
    scene = make("default")
    maps = _frame(renderer, scene, settings)
    k = settings.low.resolution
    g = read_gbuffer(renderer.levels[k]) if k > 1 else vars(maps)
    gpu = read_texture(renderer.bands["low"].output)
    voxels = renderer.voxelizer.read()
    grid = renderer.voxel_constants
    near = None
    if settings.voxel_near > 0:
        assert grid.far_start > 1.0, "the far field should begin beyond a cell"
        near = read_texture(renderer.low_near)
        c = near_constants(settings, renderer.constants["low"])
        twin_near = twins.horizon(g["position"], g["normal"], g["albedo"], g["mask"], c)
        assert_images_close(f"voxel_near_{name}", near, twin_near, 2e-3, 0.02)
        assert (near[g["mask"]][:, 3] < 0.95).any(), "the near field sees nothing"
    ref = twins.voxel_obscurance(
        g["position"], g["normal"], g["mask"], voxels, renderer.constants["low"], grid, near
    )
    assert (gpu[g["mask"]][:, 3] < 0.95).any(), "the low band sees no occlusion at all"
    assert_images_close(f"voxel_low_{name}", gpu, ref, ATOL, FRACTION)


def test_the_scene_draws_the_low_band_by_default_and_a_gbuffer_alone_the_screen(renderer):
    """``auto`` (the default): the voxel low band where the renderer has the scene, the
    screen's on a user's G-buffer; each map's settings name the source that drew it."""
    import json

    assert SSOSettings().low_source.name == "AUTO"
    with pytest.raises(SettingsError, match="voxel-resolution"):
        SSOSettings(low_source="voxels", voxel_resolution=4).validate()
    with pytest.raises(SettingsError, match="use one of screen, voxels, auto"):
        SSOSettings(low_source="guard")
    maps = _frame(renderer, make("default"), SSOSettings(voxel_resolution=24).validate())
    assert json.loads(maps.settings)["low_source"] == "voxels"
    assert renderer.voxelizer.triangles_added > 0
    from obscurances.api import compute_obscurances

    z = np.zeros((8, 8, 3), np.float32)
    z[..., 2] = -1.0
    args = (z, np.broadcast_to(np.float32([0, 0, 1]), z.shape).copy(), np.full(z.shape, 0.5))
    own = compute_obscurances(*args, projection=np.eye(4), diagonal=1.0)
    assert json.loads(own.settings)["low_source"] == "screen"
    with pytest.raises(SettingsError, match="needs the scene"):
        compute_obscurances(*args, settings=_voxels(), projection=np.eye(4), diagonal=1.0)


# ------------------------------------------------------------------------------ a persistent grid
def test_a_static_scene_is_voxelised_once(renderer):
    """After the first frame no triangle is voxelised again: the counter stays at 0, the grid
    and the band are the same bits, whatever the camera does."""
    scene = make("cornell")
    settings = SSOSettings(voxel_resolution=32).validate()
    first = _frame(renderer, scene, settings)
    assert renderer.voxelizer.triangles_added == sum(len(p.faces) for p in scene.parts)
    counts = renderer.voxelizer.read_counts().copy()
    again = _frame(renderer, scene, settings)
    assert (renderer.voxelizer.triangles_added, renderer.voxelizer.triangles_removed) == (0, 0)
    np.testing.assert_array_equal(renderer.voxelizer.read_counts(), counts)
    np.testing.assert_array_equal(again.low, first.low)
    base = auto_camera(scene.bounds, aspect=SIZE[0] / SIZE[1])
    moved = dataclasses.replace(base, eye=tuple(np.add(base.eye, (0.4, 0.2, -0.3))))
    _frame(renderer, scene, settings, moved)
    assert renderer.voxelizer.triangles_added == 0
    np.testing.assert_array_equal(renderer.voxelizer.read_counts(), counts)


def test_the_slide_voxelises_only_its_box_and_the_grid_stays_exact(renderer):
    """Each frame of the slide animation voxelises the box alone (once where it was, with -1,
    once where it is), and the grid's counts are those of that frame's scene made afresh. Its
    colours are a function of the frames so far: the largest code each cell has been given
    (a removal leaves its colour), the twins' running maximum of each frame's
    ``voxel_colours``, bit for bit."""
    anim = Animation(load_scene("slide"))
    camera = Camera((0.6, 1.6, 4.2), (0.0, 0.6, 0.5), fov=50.0).with_clip_planes(anim.bounds)
    settings = SSOSettings(voxel_resolution=48).validate()
    box = next(len(p.faces) for p in anim.scene_at(0.0).parts if p.name == "box")
    fresh = Renderer(renderer.ctx)  # its grid made afresh at every frame
    history = None  # the twins' colours of the frames so far
    try:
        for i, t in enumerate((0.0, 0.7, 1.4, 2.0)):
            scene = anim.scene_at(t)
            renderer.set_scene(scene)
            renderer.render(camera, settings, SIZE)
            if i:
                added = renderer.voxelizer.triangles_added, renderer.voxelizer.triangles_removed
                assert added == (box, box), f"frame {i}: {added}, the box has {box} triangles"
            fresh.set_scene(scene)
            fresh.render(camera, settings, SIZE)
            fresh.voxelizer.invalidate()  # the next frame's grid made afresh again
            np.testing.assert_array_equal(
                renderer.voxelizer.read_counts(), fresh.voxelizer.read_counts(), f"frame {i}"
            )
            occupied, _, _ = twins.voxelize(*twins.scene_triangles(scene), renderer.voxel_constants)
            mine = renderer.voxelizer.read_counts() > 0
            assert (mine != occupied).sum() <= 0.002 * occupied.sum(), f"frame {i}"
            codes = voxel_colours(scene, renderer.voxel_constants)[0]
            history = codes if history is None else np.maximum(history, codes)
            np.testing.assert_array_equal(renderer.voxelizer.read_codes(), history, f"frame {i}")
        stale = (renderer.voxelizer.read_counts() == 0) & (history > 0)
        assert stale.any(), "the box left no colour behind: the running maximum tests nothing"
    finally:
        fresh.release()


# ------------------------------------------------------------------------------ beyond one layer
def _reference_low(scene, maps, settings):
    from obscurances.trace import trace_reference

    return trace_reference(scene, maps, settings, spp=96, seed=3).maps.low


def test_a_ceiling_above_the_view_darkens_the_floor_as_the_scene_says(renderer):
    """The camera looks down at a floor under a ceiling it cannot see: one layer of depth holds
    nothing above the floor, the voxel grid holds the ceiling."""
    floor = _quad([[-2, 0, -2], [-2, 0, 2], [2, 0, 2], [2, 0, -2]], name="floor")
    ceiling = _quad([[-2, 0.5, -2], [2, 0.5, -2], [2, 0.5, 2], [-2, 0.5, 2]], name="ceiling")
    scene = Scene([floor, ceiling], name="ceiling")
    camera = Camera((0.0, 0.35, -1.5), (0.0, 0.0, -0.9), fov=40.0)
    screen = SSOSettings(low_source="screen").validate()
    voxels = _voxels(voxel_resolution=64)
    a = _frame(renderer, scene, screen, camera)
    assert a.mask.all(), "the view should see the floor only"
    b = _frame(renderer, scene, voxels, camera)
    truth = _reference_low(scene, b, voxels)
    t, s, v = truth[b.mask].mean(), a.low[a.mask].mean(), b.low[b.mask].mean()
    assert t < 0.9, f"the scene reference sees little occlusion ({t:.3f})"
    assert s > 0.99, f"the screen-space low band should see nothing here ({s:.3f})"
    assert abs(v - t) < 0.04, f"voxel low band {v:.3f}, scene reference {t:.3f}"
    assert np.abs(b.low - truth)[b.mask].mean() < 0.05


def test_a_wall_behind_the_camera_darkens_the_floor_as_the_scene_says(renderer):
    """A tall wall just behind the camera, out of frame: the scene reference darkens the floor
    in front of it, the screen sees nothing, the default (the low band from the scene's grid)
    sees what the reference sees."""
    floor = _quad([[-3, 0, -3], [-3, 0, 3], [3, 0, 3], [3, 0, -3]], name="floor")
    wall = _quad([[-3, 0, 1.2], [3, 0, 1.2], [3, 2.5, 1.2], [-3, 2.5, 1.2]], name="wall")
    scene = Scene([floor, wall], name="behind")
    camera = Camera((0.0, 0.8, 1.0), (0.0, 0.0, 0.2), fov=45.0)
    default = SSOSettings(voxel_resolution=64).validate()
    a = _frame(renderer, scene, SSOSettings(low_source="screen").validate(), camera)
    assert a.mask.all(), "the view should see the floor only"
    b = _frame(renderer, scene, default, camera)
    truth = _reference_low(scene, b, default)
    near = b.mask & (b.position[..., 1] < 0.0)  # the bottom half of the view: nearer the wall
    t, s, v = truth[near].mean(), a.low[near].mean(), b.low[near].mean()
    assert t < 0.95, f"the scene reference sees little occlusion ({t:.3f})"
    assert s > 0.99, f"the screen-space low band should see nothing here ({s:.3f})"
    assert abs(v - t) < 0.03, f"default low band {v:.3f}, scene reference {t:.3f}"


def test_a_thin_wall_does_not_darken_the_floor_beside_it_more_than_the_reference(renderer):
    """A wall one quad thin on a floor: the grid holds it as whole cells, and its rays start a
    cell diagonal out. Neither the default (the grid alone) nor the split (``--voxel-near``
    0.1: the near range from the depth buffer) darkens the floor at the wall's foot more than
    the reference does, and the split comes nearer the reference there: the grid alone misses
    the foot within its first cells."""
    floor = _quad([[-2, 0, -2], [-2, 0, 2], [2, 0, 2], [2, 0, -2]], name="floor")
    wall = _quad([[0.0, 0, -2], [0.0, 0, 2], [0.0, 0.8, 2], [0.0, 0.8, -2]], name="wall")
    scene = Scene([floor, wall], name="thin wall")
    camera = Camera((1.6, 1.4, 1.2), (0.3, 0.0, -0.3), fov=50.0)
    default = SSOSettings().validate()
    split = SSOSettings(voxel_near=0.1).validate()
    a = _frame(renderer, scene, default, camera)
    b = _frame(renderer, scene, split, camera)
    truth = _reference_low(scene, a, default)
    world = a.position @ np.linalg.inv(a.view)[:3, :3].T + np.linalg.inv(a.view)[:3, 3]
    beside = a.mask & (np.abs(world[..., 1]) < 1e-3) & (world[..., 0] > 0.02)
    beside &= world[..., 0] < 0.15  # the floor within about five cells of the wall's foot
    assert beside.sum() > 40
    darker = (truth - a.low)[beside].mean()
    split_darker = (truth - b.low)[beside].mean()
    assert darker < 0.03, f"the default is {darker:+.3f} darker than the scene reference"
    assert split_darker < 0.03, f"the split is {split_darker:+.3f} darker than the reference"
    assert abs(split_darker) < abs(darker), f"split {split_darker:+.3f}, default {darker:+.3f}"


def test_a_thin_pillar_in_front_keeps_the_occlusion_behind_it(renderer):
    """A thin pillar between the camera and a wall's foot: the floor beside the pillar keeps the
    wall's occlusion (the scene reference says the pillar changes it little)."""
    floor = _quad([[-2, 0, -2], [-2, 0, 2], [2, 0, 2], [2, 0, -2]], name="floor")
    wall = _quad([[-2, 0, -1], [2, 0, -1], [2, 1.5, -1], [-2, 1.5, -1]], name="wall")
    pillar = _box((-0.06, 0.0, 0.6), (0.06, 1.2, 0.72), name="pillar")
    camera = Camera((0.0, 0.9, 2.0), (0.0, 0.2, -0.8), fov=45.0)
    settings = _voxels(voxel_resolution=96)
    with_pillar = Scene([floor, wall, pillar], name="pillar")
    # A speck in a far corner gives the scene without the pillar the same bounds, hence the
    # same grid and reaches.
    speck = _box((-2.0, 0.0, 1.99), (-1.99, 1.5, 2.0), name="speck")
    without = Scene([floor, wall, speck], name="corner")
    np.testing.assert_allclose(without.bounds, with_pillar.bounds)
    a = _frame(renderer, without, settings, camera)
    b = _frame(renderer, with_pillar, settings, camera)
    floor_px = a.mask & b.mask & (np.abs(a.position - b.position).max(axis=2) < 1e-4)
    truth_a, truth_b = (
        _reference_low(without, a, settings),
        _reference_low(with_pillar, b, settings),
    )
    near = floor_px & (truth_a < 0.85)  # the floor near the wall's foot, seen in both frames
    assert near.sum() > 50
    dt = (truth_b - truth_a)[near].mean()
    dv = (b.low - a.low)[near].mean()
    assert abs(dv - dt) < 0.02, f"pillar changes the voxel band by {dv:+.3f}, the scene {dt:+.3f}"
    # Near the wall's foot the low band's quarter resolution and filter blur a crease the
    # reference resolves per pixel; the voxel band is still nearer to it than the screen's.
    screen = _frame(renderer, with_pillar, SSOSettings(low_source="screen").validate(), camera)
    err_v = np.abs(b.low - truth_b)[near].mean()
    err_s = np.abs(screen.low - truth_b)[near].mean()
    assert err_v < err_s, f"voxel low band MAE {err_v:.3f}, screen {err_s:.3f}"
    assert np.abs(b.low - truth_b)[b.mask].mean() < 0.04


def test_a_moving_part_moves_its_occlusion_in_the_same_frame(renderer):
    """The slide animation's box: each frame's grid is that frame's scene, voxelised, and the
    low band darkens where the box now is, not where it was."""
    anim = Animation(load_scene("slide"))
    camera = Camera((0.6, 1.6, 4.2), (0.0, 0.6, 0.5), fov=50.0).with_clip_planes(anim.bounds)
    settings = _voxels(voxel_resolution=48)
    grids, maps = [], []
    for t in (0.0, 2.0):
        scene = anim.scene_at(t)
        renderer.set_scene(scene)
        renderer.render(camera, settings, SIZE)
        maps.append(renderer.read_maps(settings))
        gpu = renderer.voxelizer.read()[..., 3] > 0.5
        occupied, _, _ = twins.voxelize(*twins.scene_triangles(scene), renderer.voxel_constants)
        assert (gpu != occupied).sum() <= 0.002 * occupied.sum()
        grids.append(gpu)
    assert (grids[0] != grids[1]).sum() > 20, "the grid did not follow the box"
    a, b = maps
    moved = np.abs(a.position - b.position).max(axis=2) > 1e-4
    assert 0.05 < moved.mean() < 0.5
    assert np.abs(a.low - b.low)[moved].mean() > 0.05
