"""Built-in scenes: they build, are deterministic, hit triangle targets and face the right way."""

from __future__ import annotations

import numpy as np
import pytest

from obscurances import builtin
from obscurances.errors import ModelError
from obscurances.scene import Scene


def _face_normals(part) -> tuple[np.ndarray, np.ndarray]:
    """(F, 3) unit geometric normals from the winding, and (F,) triangle areas."""
    p = part.positions.astype(np.float64)
    f = part.faces.astype(np.int64)
    n = np.cross(p[f[:, 1]] - p[f[:, 0]], p[f[:, 2]] - p[f[:, 0]])
    length = np.linalg.norm(n, axis=1)
    return n / length[:, None], 0.5 * length


@pytest.fixture(scope="module", params=builtin.names())
def built(request) -> tuple[str, Scene]:
    return request.param, builtin.make(request.param)


def test_names_and_descriptions():
    names = builtin.names()
    assert names[0] == "default"
    required = {
        "default",
        "wall",
        "city",
        "cornell",
        "plane",
        "crease",
        "redwall",
        "bump",
        "bigbox",
    }
    assert required <= set(names)
    for name in names:
        text = builtin.describe(name)
        assert text and "\n" not in text


def test_builds_and_validates(built):
    name, scene = built
    assert scene.name == name
    assert scene.triangle_count > 0
    assert scene.validate() is scene
    assert np.isfinite(scene.bounds).all()
    for part in scene.parts:
        assert part.positions.dtype == np.float32 and part.faces.dtype == np.uint32
        assert np.all((part.base_color >= 0) & (part.base_color <= 1))
        if part.colors is not None:
            assert part.colors.shape == part.positions.shape
            linear = part.colors * part.base_color
            assert np.all((linear >= 0) & (linear <= 1))


def test_deterministic(built):
    name, scene = built
    again = builtin.make(name)
    assert [p.name for p in again.parts] == [p.name for p in scene.parts]
    for a, b in zip(scene.parts, again.parts, strict=True):
        np.testing.assert_array_equal(a.positions, b.positions)
        np.testing.assert_array_equal(a.faces, b.faces)
        np.testing.assert_array_equal(a.base_color, b.base_color)
        if a.colors is not None:
            np.testing.assert_array_equal(a.colors, b.colors)


def test_no_degenerate_triangles_and_normals_match_winding(built):
    _, scene = built
    for part in scene.parts:
        normals, area = _face_normals(part)
        assert area.min() > 1e-8, part.name
        assert part.normals is not None
        np.testing.assert_allclose(np.linalg.norm(part.normals, axis=1), 1.0, atol=1e-5)
        # Every stored vertex normal lies on the front side of its triangles.
        mean_vertex_normal = part.normals[part.faces.astype(np.int64)].sum(axis=1)
        assert (np.einsum("ij,ij->i", normals, mean_vertex_normal) > 0).all(), part.name


def test_floors_face_up(built):
    _, scene = built
    floors = [p for p in scene.parts if p.name in ("floor", "ground")]
    if scene.name != "plane":
        assert floors, scene.name
    for part in floors:
        normals, _ = _face_normals(part)
        np.testing.assert_allclose(normals, np.tile([0.0, 1.0, 0.0], (len(normals), 1)), atol=1e-6)
        assert np.allclose(part.positions[:, 1], part.positions[0, 1])


def _assert_faces_point_out(part) -> None:
    p = part.positions.astype(np.float64)
    f = part.faces.astype(np.int64)
    normals, _ = _face_normals(part)
    centre = 0.5 * (p.min(axis=0) + p.max(axis=0))
    outward = np.einsum("ij,ij->i", p[f].mean(axis=1) - centre, normals)
    assert (outward > 0).all(), part.name


@pytest.mark.parametrize(
    ("scene", "parts"),
    [
        ("cornell", ["tall block", "short block"]),
        ("bump", ["bump"]),
        ("bigbox", ["box"]),
        ("default", ["sphere", "column", "yellow box", "block", "blue cube"]),
    ],
)
def test_solids_face_outward(scene, parts):
    by_name = {p.name: p for p in builtin.make(scene).parts}
    for name in parts:
        _assert_faces_point_out(by_name[name])


def test_box_helper_is_closed_and_outward():
    box = builtin._box((0.0, 1.0, 2.0), (1.0, 3.0, 2.5), density=4.0)
    part = type("P", (), {})()
    part.positions, part.faces, part.name = box.positions, box.faces, "box"
    _assert_faces_point_out(part)
    normals, area = _face_normals(part)
    assert np.isclose(area.sum(), 2 * (1 * 2 + 1 * 0.5 + 2 * 0.5))  # surface area of the box
    # Closed and consistently wound: the area-weighted normals cancel.
    np.testing.assert_allclose((normals * area[:, None]).sum(axis=0), 0.0, atol=1e-9)


def test_cornell_colours_and_orientation():
    scene = builtin.make("cornell")
    parts = {p.name: p for p in scene.parts}
    np.testing.assert_allclose(parts["left wall"].base_color, [0.63, 0.065, 0.05], rtol=1e-6)
    np.testing.assert_allclose(parts["right wall"].base_color, [0.14, 0.45, 0.091], rtol=1e-6)
    for name in ("floor", "ceiling", "back wall", "tall block", "short block"):
        np.testing.assert_allclose(parts[name].base_color, [0.725, 0.71, 0.68], rtol=1e-6)
    # Walls face into the box, which is open toward +Z.
    for name, inward in (
        ("left wall", [1, 0, 0]),
        ("right wall", [-1, 0, 0]),
        ("back wall", [0, 0, 1]),
        ("ceiling", [0, -1, 0]),
    ):
        normals, _ = _face_normals(parts[name])
        np.testing.assert_allclose(normals, np.tile(inward, (len(normals), 1)), atol=1e-6)
    np.testing.assert_allclose(scene.bounds, [[-1, 0, -1], [1, 2, 1]], atol=1e-6)


def test_default_walls_face_the_room():
    parts = {p.name: p for p in builtin.make("default").parts}
    for name, inward in (("red wall", [1, 0, 0]), ("green wall", [0, 0, 1])):
        normals, _ = _face_normals(parts[name])
        np.testing.assert_allclose(normals, np.tile(inward, (len(normals), 1)), atol=1e-6)
    # The brick panel sits on the green wall and sticks out into the room.
    assert parts["bricks"].positions[:, 2].min() == pytest.approx(-2.5)
    assert parts["bricks"].positions[:, 2].max() > -2.5


def test_analytic_scene_geometry():
    plane = builtin.make("plane")
    assert plane.triangle_count == 2
    np.testing.assert_allclose(plane.bounds, [[-2, -2, 0], [2, 2, 0]])
    np.testing.assert_allclose(_face_normals(plane.parts[0])[0], [[0, 0, 1]] * 2, atol=1e-6)
    for name, wall_color in (("crease", [1, 1, 1]), ("redwall", [0.8, 0.05, 0.05])):
        parts = {p.name: p for p in builtin.make(name).parts}
        np.testing.assert_allclose(parts["wall"].base_color, wall_color, rtol=1e-6)
        np.testing.assert_allclose(parts["floor"].base_color, [1, 1, 1])
        np.testing.assert_allclose(_face_normals(parts["wall"])[0], [[0, 0, 1]] * 2, atol=1e-6)
        assert parts["floor"].positions[:, 2].min() == 0.0  # floor extends toward +Z
        assert parts["floor"].positions[:, 2].max() > 0.0
    bump = {p.name: p for p in builtin.make("bump").parts}
    floor_width = np.ptp(bump["floor"].positions[:, 0])
    assert np.isclose(np.ptp(bump["bump"].positions[:, 0]) / floor_width, 0.02)
    big = {p.name: p for p in builtin.make("bigbox").parts}
    assert np.isclose(
        np.ptp(big["box"].positions[:, 0]) / np.ptp(big["floor"].positions[:, 0]), 0.3
    )


def test_wall_has_many_bricks_with_varied_colour_and_depth():
    parts = {p.name: p for p in builtin.make("wall").parts}
    bricks = parts["bricks"]
    assert bricks.triangle_count // 10 > 300  # 5 sides of 2 triangles per brick
    assert bricks.colors is not None and np.ptp(bricks.colors[:, 0]) > 0.2
    assert len(np.unique(np.round(bricks.positions[:, 2], 4))) > 20  # varying protrusion
    r, g, b = bricks.base_color
    assert r > g > b  # warm


@pytest.mark.parametrize("target", [100_000, 400_000])
def test_city_triangle_targets(target):
    scene = builtin.make("city", target)
    assert abs(scene.triangle_count - target) <= 0.1 * target
    # The layout does not move with the target.
    np.testing.assert_allclose(scene.bounds, builtin.make("city").bounds)


def test_city_largest_target():
    scene = builtin.make("city", 1_600_000)
    assert abs(scene.triangle_count - 1_600_000) <= 160_000


def test_city_colours_and_limits():
    scene = builtin.make("city")
    assert 3_000 <= scene.triangle_count <= 7_000
    colours = {p.name for p in scene.parts}
    assert {"ground", "red", "yellow", "blue", "green", "white"} <= colours
    with pytest.raises(ModelError, match="triangle target"):
        builtin.make("city", 10)


def test_other_scenes_ignore_triangle_target():
    assert builtin.make("cornell", 400_000).triangle_count == builtin.make("cornell").triangle_count


def test_unknown_name():
    with pytest.raises(ModelError, match="not a built-in scene") as err:
        builtin.make("nope")
    assert "cornell" in str(err.value) and "\n" not in str(err.value)
