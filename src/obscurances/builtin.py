"""Built-in scenes, generated in code with NumPy only.

Every scene is in world units (metres-ish), +Y up, and meant to be seen from the +Z side. Faces are
counter-clockwise seen from outside (box normals point out of the solid, floors face +Y). Faces of a
solid that rest on the floor or against a wall are left out, so no two surfaces are coplanar. Each
vertex carries the exact flat (boxes, quads) or smooth (sphere, column) normal in
``MeshPart.normals``. All colours are linear RGB. Random variation (brick colours, building heights)
comes from fixed seeds, so two builds are identical.

``make(name, triangles)`` takes a triangle target that only ``city`` uses; the other scenes ignore
it.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from .errors import ModelError
from .scene import MeshPart, Scene

# Analytic test scenes use an exactly white albedo so that shading equals the obscurance term.
WHITE = (1.0, 1.0, 1.0)
RED = (0.8, 0.05, 0.05)

CORNELL_RED = (0.63, 0.065, 0.05)
CORNELL_GREEN = (0.14, 0.45, 0.091)
CORNELL_WHITE = (0.725, 0.71, 0.68)

# Triangle limits of the tessellated city: below CITY_MIN_TRIANGLES not even one cell per face fits.
CITY_DEFAULT_TRIANGLES = 5_000
CITY_MAX_TRIANGLES = 20_000_000


# --------------------------------------------------------------------------- geometry helpers
class _Mesh:
    """Positions (V, 3), faces (F, 3) and normals (V, 3) of one piece, float64 / int64."""

    __slots__ = ("faces", "normals", "positions")

    def __init__(self, positions: np.ndarray, faces: np.ndarray, normals: np.ndarray):
        self.positions = np.asarray(positions, np.float64).reshape(-1, 3)
        self.faces = np.asarray(faces, np.int64).reshape(-1, 3)
        self.normals = np.asarray(normals, np.float64).reshape(-1, 3)

    @staticmethod
    def concat(meshes: list[_Mesh]) -> _Mesh:
        if len(meshes) == 1:
            return meshes[0]
        offsets = np.cumsum([0] + [m.positions.shape[0] for m in meshes[:-1]])
        return _Mesh(
            np.concatenate([m.positions for m in meshes]),
            np.concatenate([m.faces + o for m, o in zip(meshes, offsets, strict=True)]),
            np.concatenate([m.normals for m in meshes]),
        )

    def rotated_y(self, degrees: float, pivot: tuple[float, float, float]) -> _Mesh:
        """Rotate about the vertical axis through ``pivot`` (counter-clockwise seen from +Y)."""
        a = np.radians(degrees)
        c, s = np.cos(a), np.sin(a)
        r = np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])
        p = np.asarray(pivot, np.float64)
        return _Mesh((self.positions - p) @ r.T + p, self.faces, self.normals @ r.T)


def _grid(origin, u, v, nu: int = 1, nv: int = 1) -> _Mesh:
    """A parallelogram ``origin + s*u + t*v`` (s, t in [0, 1]) split into nu × nv quads.

    Triangles are counter-clockwise around the normal ``u × v`` (which is the front side).
    """
    origin, u, v = (np.asarray(x, np.float64) for x in (origin, u, v))
    s = np.linspace(0.0, 1.0, nu + 1)
    t = np.linspace(0.0, 1.0, nv + 1)
    ss, tt = np.meshgrid(s, t, indexing="ij")  # (nu+1, nv+1)
    pos = origin + ss.reshape(-1, 1) * u + tt.reshape(-1, 1) * v
    idx = np.arange((nu + 1) * (nv + 1)).reshape(nu + 1, nv + 1)
    a, b = idx[:-1, :-1].ravel(), idx[1:, :-1].ravel()
    c, d = idx[1:, 1:].ravel(), idx[:-1, 1:].ravel()
    faces = np.concatenate([np.stack([a, b, c], 1), np.stack([a, c, d], 1)])
    n = np.cross(u, v)
    n = n / np.linalg.norm(n)
    return _Mesh(pos, faces, np.broadcast_to(n, pos.shape))


def _box_sides(lo, hi) -> dict[str, tuple[np.ndarray, np.ndarray, np.ndarray]]:
    """(origin, u, v) of each box side with ``u × v`` pointing out of the box."""
    (x0, y0, z0), (x1, y1, z1) = lo, hi
    sx, sy, sz = x1 - x0, y1 - y0, z1 - z0
    return {
        "+x": ((x1, y0, z1), (0, 0, -sz), (0, sy, 0)),
        "-x": ((x0, y0, z0), (0, 0, sz), (0, sy, 0)),
        "+y": ((x0, y1, z1), (sx, 0, 0), (0, 0, -sz)),
        "-y": ((x0, y0, z0), (sx, 0, 0), (0, 0, sz)),
        "+z": ((x0, y0, z1), (sx, 0, 0), (0, sy, 0)),
        "-z": ((x1, y0, z0), (-sx, 0, 0), (0, sy, 0)),
    }


def _box(lo, hi, omit: tuple[str, ...] = (), density: float = 0.0) -> _Mesh:
    """Axis-aligned box from corner ``lo`` to ``hi`` with outward normals.

    ``omit`` lists sides to leave out ("-y" for a box standing on the floor, "-z" against a wall
    at its back). ``density`` > 0 tessellates each side into about ``density`` cells per unit.
    """
    return _Mesh.concat(_box_sides_grids(lo, hi, omit, density))


def _box_sides_grids(lo, hi, omit: tuple[str, ...] = (), density: float = 0.0) -> list[_Mesh]:
    """The sides of :func:`_box`, unconcatenated (the city concatenates once per colour)."""
    lo, hi = np.asarray(lo, np.float64), np.asarray(hi, np.float64)
    pieces = []
    for side, (o, u, v) in _box_sides(lo, hi).items():
        if side in omit:
            continue
        nu, nv = _cells(np.linalg.norm(u), density), _cells(np.linalg.norm(v), density)
        pieces.append(_grid(o, u, v, int(nu), int(nv)))
    return pieces


def _cells(length, density: float):
    """Cells along an edge of ``length`` at ``density`` cells per unit (at least 1)."""
    return np.maximum(1, np.round(np.asarray(length) * density).astype(np.int64))


def _floor(x0: float, x1: float, z0: float, z1: float, y: float = 0.0) -> _Mesh:
    """Horizontal quad facing +Y over [x0, x1] × [z0, z1] (2 triangles)."""
    return _grid((x0, y, z1), (x1 - x0, 0, 0), (0, 0, z0 - z1))


def _icosphere(center, radius: float, subdivisions: int) -> _Mesh:
    """Sphere of 20·4^subdivisions triangles, smooth outward normals."""
    g = (1.0 + 5.0**0.5) / 2.0
    v = np.array(
        [[-1, g, 0], [1, g, 0], [-1, -g, 0], [1, -g, 0], [0, -1, g], [0, 1, g],
         [0, -1, -g], [0, 1, -g], [g, 0, -1], [g, 0, 1], [-g, 0, -1], [-g, 0, 1]],
        np.float64,
    )  # fmt: skip
    f = np.array(
        [[0, 11, 5], [0, 5, 1], [0, 1, 7], [0, 7, 10], [0, 10, 11], [1, 5, 9], [5, 11, 4],
         [11, 10, 2], [10, 7, 6], [7, 1, 8], [3, 9, 4], [3, 4, 2], [3, 2, 6], [3, 6, 8],
         [3, 8, 9], [4, 9, 5], [2, 4, 11], [6, 2, 10], [8, 6, 7], [9, 8, 1]],
        np.int64,
    )  # fmt: skip
    v /= np.linalg.norm(v, axis=1, keepdims=True)
    for _ in range(subdivisions):
        edges = np.sort(np.concatenate([f[:, [0, 1]], f[:, [1, 2]], f[:, [2, 0]]]), axis=1)
        unique, inverse = np.unique(edges, axis=0, return_inverse=True)
        mid = v[unique].mean(axis=1)
        mid /= np.linalg.norm(mid, axis=1, keepdims=True)
        ab, bc, ca = inverse.reshape(3, -1) + len(v)  # midpoints of edges 01, 12, 20
        v = np.concatenate([v, mid])
        a, b, c = f.T
        f = np.concatenate(
            [np.stack(t, 1) for t in ((a, ab, ca), (b, bc, ab), (c, ca, bc), (ab, bc, ca))]
        )
    return _orient_outward(_Mesh(np.asarray(center) + radius * v, f, v))


def _cylinder(center_xz, radius: float, height: float, segments: int) -> _Mesh:
    """Vertical cylinder standing on y = 0 with a top cap (no bottom), smooth sides."""
    cx, cz = center_xz
    a = np.linspace(0.0, 2.0 * np.pi, segments + 1)  # seam vertex duplicated for simplicity
    ring = np.stack([np.cos(a), np.zeros_like(a), np.sin(a)], 1)
    base = np.array([cx, 0.0, cz])
    bottom = base + radius * ring
    top = bottom + np.array([0.0, height, 0.0])
    n = segments + 1
    i = np.arange(segments)
    side = _Mesh(
        np.concatenate([bottom, top]),
        np.concatenate([np.stack([i, i + n, i + 1], 1), np.stack([i + 1, i + n, i + n + 1], 1)]),
        np.concatenate([ring, ring]),
    )
    cap_pos = np.concatenate([base[None] + [0.0, height, 0.0], top[:-1]])
    cap = _Mesh(
        cap_pos,
        np.stack([np.zeros(segments, np.int64), 1 + i, 1 + (i + 1) % segments], 1),
        np.broadcast_to([0.0, 1.0, 0.0], cap_pos.shape),
    )
    return _orient_outward(_Mesh.concat([side, cap]))


def _orient_outward(m: _Mesh) -> _Mesh:
    """Flip triangles whose winding disagrees with their (outward) vertex normals."""
    p, f = m.positions, m.faces.copy()
    fn = np.cross(p[f[:, 1]] - p[f[:, 0]], p[f[:, 2]] - p[f[:, 0]])
    flip = np.einsum("ij,ij->i", fn, m.normals[f].sum(axis=1)) < 0
    f[flip] = f[flip][:, ::-1]
    return _Mesh(p, f, m.normals)


def _brick_relief(
    x0: float, x1: float, y0: float, y1: float, z: float, size, rng, depth=(0.02, 0.04)
) -> tuple[_Mesh, np.ndarray]:
    """Running-bond bricks on the plane z = ``z``, protruding toward +Z (no back faces).

    ``size`` = (length, height, mortar gap). Returns the bricks and a (V, 3) per-vertex colour
    factor (one random factor per brick, mean about 1). Some bricks stick out or sink in further.
    """
    length, height, gap = size
    meshes, factors = [], []
    row = 0
    y = y0 + gap
    while y + height <= y1 - gap + 1e-9:
        x = x0 + gap - (length + gap) / 2.0 * (row % 2)  # every other row shifted by half a brick
        while x < x1 - gap - 1e-9:
            bx0, bx1 = max(x, x0 + gap), min(x + length, x1 - gap)
            if bx1 - bx0 > 0.25 * length:  # skip slivers at the row ends
                r = rng.random()
                d = rng.uniform(*depth) * (2.0 if r < 0.1 else 0.4 if r < 0.15 else 1.0)
                brick = _box((bx0, y, z), (bx1, y + height, z + d), omit=("-z",))
                tint = rng.uniform(0.78, 1.15) * rng.uniform(0.92, 1.08, 3)
                meshes.append(brick)
                factors.append(np.broadcast_to(tint, brick.positions.shape))
            x += length + gap
        y += height + gap
        row += 1
    return _Mesh.concat(meshes), np.concatenate(factors)


class _Builder:
    """Collect pieces per material and turn them into a validated :class:`Scene`."""

    def __init__(self) -> None:
        self._parts: dict[str, tuple[tuple[float, float, float], list, list]] = {}

    def add(
        self, material: str, color, mesh: _Mesh | list[_Mesh], factors: np.ndarray | None = None
    ) -> None:
        """Append ``mesh`` (or several, without ``factors``) to ``material`` of linear ``color``."""
        meshes = mesh if isinstance(mesh, list) else [mesh]
        entry = self._parts.setdefault(material, (tuple(color), [], []))
        entry[1].extend(meshes)
        entry[2].extend([factors] if len(meshes) == 1 else [None] * len(meshes))

    def scene(self, name: str) -> Scene:
        parts = []
        for material, (color, meshes, factors) in self._parts.items():
            m = _Mesh.concat(meshes)
            colors = None
            if any(f is not None for f in factors):
                colors = np.concatenate(
                    [
                        np.ones_like(mm.positions) if f is None else f
                        for mm, f in zip(meshes, factors, strict=True)
                    ]
                )
            parts.append(
                MeshPart(
                    positions=m.positions,
                    faces=m.faces,
                    base_color=color,
                    colors=colors,
                    normals=m.normals,
                    name=material,
                )
            )
        return Scene(parts, name=name).validate()


# --------------------------------------------------------------------------- scenes
def _plane(triangles: int | None = None) -> Scene:
    """Square quad x, y in [-2, 2], z = 0, facing +Z; white (1, 1, 1); 2 triangles; part "plane"."""
    b = _Builder()
    b.add("plane", WHITE, _grid((-2, -2, 0), (4, 0, 0), (0, 4, 0)))
    return b.scene("plane")


def _crease(triangles: int | None = None, wall_color=WHITE, name: str = "crease") -> Scene:
    """Right-angle crease along the x axis, both sides white (1, 1, 1); 4 triangles.

    Parts: "floor" y = 0 over x in [-2, 2], z in [0, 4] (facing +Y); "wall" z = 0 over
    x in [-2, 2], y in [0, 4] (facing +Z).
    """
    b = _Builder()
    b.add("floor", WHITE, _floor(-2, 2, 0, 4))
    b.add("wall", wall_color, _grid((-2, 0, 0), (4, 0, 0), (0, 4, 0)))
    return b.scene(name)


def _redwall(triangles: int | None = None) -> Scene:
    """As ``crease`` (floor y = 0, z in [0, 4]; wall z = 0, y in [0, 4]; x in [-2, 2]) but the wall
    is red (0.8, 0.05, 0.05); the floor stays white (1, 1, 1)."""
    return _crease(wall_color=RED, name="redwall")


def _bump(triangles: int | None = None) -> Scene:
    """White floor y = 0 over x, z in [-5, 5] (width 10, part "floor") with one white box
    x, z in [-0.1, 0.1], y in [0, 0.2] (2 % of the floor width, part "bump", no bottom face);
    12 triangles."""
    b = _Builder()
    b.add("floor", WHITE, _floor(-5, 5, -5, 5))
    b.add("bump", WHITE, _box((-0.1, 0, -0.1), (0.1, 0.2, 0.1), omit=("-y",)))
    return b.scene("bump")


def _bigbox(triangles: int | None = None) -> Scene:
    """White floor y = 0 over x, z in [-5, 5] (part "floor") with one white box x, z in
    [-1.5, 1.5], y in [0, 3] (30 % of the floor width, part "box", no bottom face); 12 triangles."""
    b = _Builder()
    b.add("floor", WHITE, _floor(-5, 5, -5, 5))
    b.add("box", WHITE, _box((-1.5, 0, -1.5), (1.5, 3, 1.5), omit=("-y",)))
    return b.scene("bigbox")


def _cornell(triangles: int | None = None) -> Scene:
    """Cornell box, open toward +Z: x in [-1, 1], y in [0, 2], z in [-1, 1] (no light, no front).

    Parts: "floor" (y = 0, +Y), "ceiling" (y = 2, -Y), "back wall" (z = -1, +Z), all white
    (0.725, 0.71, 0.68); "left wall" (x = -1, +X) red (0.63, 0.065, 0.05); "right wall" (x = 1, -X)
    green (0.14, 0.45, 0.091); "tall block" 0.6 × 1.2 × 0.6 centred at (-0.33, 0.6, -0.29) turned
    +17° and "short block" 0.6 × 0.6 × 0.6 centred at (0.33, 0.3, 0.37) turned -17°, both white,
    no bottom faces. 30 triangles.
    """
    b = _Builder()
    b.add("floor", CORNELL_WHITE, _floor(-1, 1, -1, 1))
    b.add("ceiling", CORNELL_WHITE, _grid((-1, 2, -1), (2, 0, 0), (0, 0, 2)))
    b.add("back wall", CORNELL_WHITE, _grid((-1, 0, -1), (2, 0, 0), (0, 2, 0)))
    b.add("left wall", CORNELL_RED, _grid((-1, 0, 1), (0, 0, -2), (0, 2, 0)))
    b.add("right wall", CORNELL_GREEN, _grid((1, 0, -1), (0, 0, 2), (0, 2, 0)))
    for name, (cx, cz), h, angle in (
        ("tall block", (-0.33, -0.29), 1.2, 17.0),
        ("short block", (0.33, 0.37), 0.6, -17.0),
    ):
        box = _box((cx - 0.3, 0, cz - 0.3), (cx + 0.3, h, cz + 0.3), omit=("-y",))
        b.add(name, CORNELL_WHITE, box.rotated_y(angle, (cx, 0, cz)))
    return b.scene("cornell")


def _wall(triangles: int | None = None) -> Scene:
    """Brick relief wall (the paper's Figure 1), 4562 triangles.

    Parts: "wall" mortar plane z = 0 over x in [-2, 2], y in [0, 2.5] facing +Z, grey
    (0.42, 0.40, 0.36); "ledge" box x in [-2, 2], y in [0, 0.2], z in [0, 0.15], stone grey;
    "bricks": running-bond bricks 0.22 × 0.075 with 0.012 mortar gaps over y in [0.2, 2.5],
    protruding 0.025–0.04 (a tenth twice that, a twentieth sunk to 40 %), warm red-brown with a
    per-brick colour factor in ``colors``; "floor" y = 0 over x in [-2, 2], z in [0, 1.5], grey.
    """
    rng = np.random.default_rng(1)
    b = _Builder()
    b.add("wall", (0.42, 0.40, 0.36), _grid((-2, 0, 0), (4, 0, 0), (0, 2.5, 0)))
    b.add("ledge", (0.5, 0.49, 0.46), _box((-2, 0, 0), (2, 0.2, 0.15), omit=("-y", "-z")))
    bricks, factors = _brick_relief(
        -2, 2, 0.2, 2.5, 0.0, (0.22, 0.075, 0.012), rng, depth=(0.025, 0.04)
    )
    b.add("bricks", (0.40, 0.12, 0.06), bricks, factors)
    b.add("floor", (0.3, 0.29, 0.27), _floor(-2, 2, 0, 1.5))
    return b.scene("wall")


def _default(triangles: int | None = None) -> Scene:
    """A room corner with all three obscurance frequencies, 9022 triangles.

    Bounds x in [-3, 3], y in [0, 3], z in [-2.5, 2.5]. Parts: "floor" y = 0 light grey (+Y);
    "red wall" x = -3 (+X) and "green wall" z = -2.5 (+Z), both 3 high, meeting in the back-left
    corner; "bricks": a relief panel of small bricks (0.16 × 0.07, 0.02–0.035 deep) on the green
    wall over x in [-0.7, 2.8], y in [1.1, 2.7] (high frequency); "stairs": four 0.2-high, 0.3-deep
    steps over x in [1.4, 2.8] rising toward the green wall, and "column": cylinder r = 0.22, 2.4 at
    (2.4, -0.5) (mid frequency); "sphere": icosphere r = 0.9 at (-1.9, 0.9, -1.4), 0.2 from both
    walls (low frequency); "block" 0.8 × 0.6 × 0.7 white at the back with a "blue cube" (0.4) on
    it, and a saturated "yellow box" 1.0 × 0.5 × 0.8 turned 25° on the floor at (-0.4, 0.6) for
    colour bleeding.
    """
    rng = np.random.default_rng(2)
    b = _Builder()
    b.add("floor", (0.8, 0.8, 0.78), _floor(-3, 3, -2.5, 2.5))
    b.add("red wall", (0.7, 0.06, 0.05), _grid((-3, 0, 2.5), (0, 0, -5), (0, 3, 0)))
    b.add("green wall", (0.08, 0.45, 0.1), _grid((-3, 0, -2.5), (6, 0, 0), (0, 3, 0)))
    bricks, factors = _brick_relief(
        -0.7, 2.8, 1.1, 2.7, -2.5, (0.16, 0.07, 0.014), rng, depth=(0.02, 0.035)
    )
    b.add("bricks", (0.62, 0.5, 0.38), bricks, factors)
    for k in range(4):  # step k: 0.2 (k + 1) high, 0.3 deep, its back against step k + 1
        z1 = -2.5 + 0.3 * (4 - k)
        step = _box((1.4, 0, z1 - 0.3), (2.8, 0.2 * (k + 1), z1), omit=("-y", "-z"))
        b.add("stairs", (0.7, 0.7, 0.7), step)
    b.add("column", (0.8, 0.78, 0.74), _cylinder((2.4, -0.5), 0.22, 2.4, 48))
    b.add("sphere", (0.75, 0.75, 0.75), _icosphere((-1.9, 0.9, -1.4), 0.9, 4))
    b.add("block", (0.8, 0.8, 0.8), _box((-0.4, 0, -2.2), (0.4, 0.6, -1.5), omit=("-y",)))
    b.add("blue cube", (0.05, 0.12, 0.7), _box((-0.2, 0.6, -2.05), (0.2, 1.0, -1.65), ("-y",)))
    yellow = _box((-0.9, 0, 0.2), (0.1, 0.5, 1.0), omit=("-y",)).rotated_y(25.0, (-0.4, 0, 0.6))
    b.add("yellow box", (0.85, 0.6, 0.03), yellow)
    return b.scene("default")


def _slide(triangles: int | None = None) -> Scene:
    """A box against a wall, which ``obscurances animate`` slides away (a disocclusion).

    Parts: "floor" y = 0 over x in [-3, 3], z in [0, 3] (+Y) and "wall" z = 0 over x in [-3, 3],
    y in [0, 2.5] (+Z), both light grey (0.8, 0.8, 0.78); "box" 1 × 1 × 1 over x in [-1.8, -0.8],
    y in [0, 1], z in [0.01, 1.01], orange (0.8, 0.35, 0.08), no bottom face: 1 cm off the wall
    so that its back face is not coplanar with it. 14 triangles. Its motion (a slide by
    (2.4, 0, 0.9) and back) is in :mod:`obscurances.animation`: the wall the box hid comes into
    view, the ghosting test of temporal accumulation.
    """
    b = _Builder()
    b.add("floor", (0.8, 0.8, 0.78), _floor(-3, 3, 0, 3))
    b.add("wall", (0.8, 0.8, 0.78), _grid((-3, 0, 0), (6, 0, 0), (0, 2.5, 0)))
    b.add("box", (0.8, 0.35, 0.08), _box((-1.8, 0, 0.01), (-0.8, 1, 1.01), omit=("-y",)))
    return b.scene("slide")


# City: a fixed layout (so the view does not change with the triangle target); only the facade
# tessellation density grows with ``triangles``.
_CITY_COLORS = {
    "red": (0.7, 0.08, 0.06),
    "yellow": (0.85, 0.65, 0.05),
    "blue": (0.06, 0.18, 0.7),
    "green": (0.1, 0.5, 0.12),
    "white": (0.8, 0.8, 0.78),
}


def _city_layout() -> list[tuple[str, np.ndarray, np.ndarray]]:
    """64 (colour, lo, hi) boxes: 4 × 4 blocks (pitch 4, streets 1 wide) of 2 × 2 lots."""
    rng = np.random.default_rng(5)
    names = list(_CITY_COLORS)
    out = []
    for bx in range(4):
        for bz in range(4):
            for lx in range(2):
                for lz in range(2):
                    x0 = -7.5 + 4 * bx + 1.5 * lx
                    z0 = -7.5 + 4 * bz + 1.5 * lz
                    inset = rng.uniform(0.05, 0.25, 4)
                    h = rng.uniform(0.8, 3.5) * (2.2 if rng.random() < 0.15 else 1.0)
                    lo = np.array([x0 + inset[0], 0.0, z0 + inset[1]])
                    hi = np.array([x0 + 1.5 - inset[2], h, z0 + 1.5 - inset[3]])
                    out.append((names[rng.integers(len(names))], lo, hi))
    return out


def _city_triangles(layout, density: float) -> int:
    """Triangle count of the city at ``density`` cells per unit (ground: 2)."""
    size = np.array([hi - lo for _, lo, hi in layout])  # (B, 3)
    nx, ny, nz = (_cells(size[:, k], density) for k in range(3))
    return int(2 * (2 * nx * ny + 2 * nz * ny + nx * nz).sum() + 2)


def _city(triangles: int | None = None) -> Scene:
    """A city of 64 box buildings on a grey ground (the paper's Figure 5).

    Ground "ground" y = 0 over x, z in [-10, 10] grey (0.5, 0.5, 0.5), 2 triangles. Buildings fill
    x, z in [-7.5, 7.5] in 4 × 4 blocks (3 wide, streets 1 wide) of 2 × 2 lots; each is a box
    1.0–1.35 wide and 0.8–6.14 high (bounds y in [0, 6.14]), coloured red, yellow, blue, green or
    white (one part per colour, named so), without bottom faces. ``triangles`` (default 5000) sets
    the facade grid density so the total lands within 1 % of it (for targets from about 5000); the
    layout never changes. At least 642 triangles (one cell per face), at most 20 million.
    """
    target = CITY_DEFAULT_TRIANGLES if triangles is None else int(triangles)
    layout = _city_layout()
    minimum = _city_triangles(layout, 0.0)
    if target < minimum or target > CITY_MAX_TRIANGLES:
        raise ModelError(
            f"city triangle target {target} is outside {minimum}..{CITY_MAX_TRIANGLES}",
            f"ask for between {minimum} and {CITY_MAX_TRIANGLES} triangles, e.g. 'city:400k'",
        )
    # The count grows monotonically (in steps) with the density: bisect for the closest one.
    lo_d, hi_d = 0.0, 1.0
    while _city_triangles(layout, hi_d) < target:
        hi_d *= 2.0
    best = min((lo_d, hi_d), key=lambda d: abs(_city_triangles(layout, d) - target))
    for _ in range(50):
        mid = 0.5 * (lo_d + hi_d)
        count = _city_triangles(layout, mid)
        if abs(count - target) < abs(_city_triangles(layout, best) - target):
            best = mid
        if count < target:
            lo_d = mid
        else:
            hi_d = mid
    b = _Builder()
    b.add("ground", (0.5, 0.5, 0.5), _floor(-10, 10, -10, 10))
    for color, lo, hi in layout:
        b.add(color, _CITY_COLORS[color], _box_sides_grids(lo, hi, ("-y",), best))
    return b.scene("city")


SCENES: dict[str, tuple[Callable[[int | None], Scene], str]] = {
    "default": (_default, "room corner: red and green walls, brick panel, stairs, sphere, boxes"),
    "wall": (_wall, "brick relief wall on a floor strip (paper Figure 1)"),
    "city": (_city, "64 coloured box buildings on a grey ground (paper Figure 5); city:400k"),
    "cornell": (_cornell, "Cornell box with red and green walls and two blocks, open to +Z"),
    "slide": (_slide, "a box against a wall that 'animate' slides away (disocclusion)"),
    "plane": (_plane, "one white 4 x 4 quad facing +Z (test scene)"),
    "crease": (_crease, "white floor meeting a white wall at a right angle (test scene)"),
    "redwall": (_redwall, "white floor meeting a red wall at a right angle (test scene)"),
    "bump": (_bump, "white 10 x 10 floor with one 0.2 box bump (test scene)"),
    "bigbox": (_bigbox, "white 10 x 10 floor with one 3 x 3 x 3 box (test scene)"),
}


def names() -> list[str]:
    """Names of the built-in scenes, the default first."""
    return list(SCENES)


def describe(name: str) -> str:
    """One-line description of a built-in scene."""
    return SCENES[_check(name)][1]


def make(name: str, triangles: int | None = None) -> Scene:
    """Build the named scene (validated, ``Scene.name`` = ``name``).

    ``triangles`` is a target triangle count used by ``city`` only; other scenes ignore it.
    """
    return SCENES[_check(name)][0](triangles)


def _check(name: str) -> str:
    if name not in SCENES:
        raise ModelError(
            f"'{name}' is not a built-in scene",
            f"use one of {', '.join(SCENES)}",
        )
    return name
