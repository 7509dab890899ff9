"""``voxelize.vert`` / ``.geom`` / ``.frag``: the scene's voxel grid."""

from __future__ import annotations

import numpy as np

from ..scene import Scene
from ..settings import (
    VoxelConstants,
)
from ._common import F32


def _triangle_box_overlap(v: np.ndarray) -> np.ndarray:
    """(P,) bool: triangles (P, 3, 3), relative to their cell's centre, touch the cell
    [-1/2, 1/2]³ (closed). The separating-axis test of Akenine-Möller, "Fast 3D Triangle-Box
    Overlap Testing" (JGT 2001): the box's 3 axes, the triangle's normal, and the 9 cross
    products of its edges with the axes; ``voxelize.frag``'s ``sso_overlap`` is its twin."""
    h = F32(0.5)
    out = np.ones(len(v), bool)
    for axis in range(3):  # the box's faces
        out &= (v[:, :, axis].min(axis=1) <= h) & (v[:, :, axis].max(axis=1) >= -h)
    edges = (v[:, 1] - v[:, 0], v[:, 2] - v[:, 1], v[:, 0] - v[:, 2])
    normal = np.cross(edges[0], edges[1])
    r = h * np.abs(normal).sum(axis=1)
    out &= np.abs((normal * v[:, 0]).sum(axis=1)) <= r  # the triangle's plane
    unit = np.eye(3, dtype=F32)
    for e in edges:
        for axis in range(3):
            a = np.cross(e, unit[axis])
            p = (v * a[:, None, :]).sum(axis=2)
            r = h * np.abs(a).sum(axis=1)
            out &= (p.min(axis=1) <= r) & (p.max(axis=1) >= -r)
    return out


def scene_triangles(scene: Scene) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Every triangle of ``scene`` in world units, (T, 3, 3) float32, with each one's least and
    largest linear albedo per channel, (T, 3) each: base colour × vertex colours (a textured
    part's texture can bring any value in [0, base colour])."""
    tris, lows, highs = [], [], []
    for part in scene.parts:
        t = np.asarray(part.positions, F32)[part.faces]
        base = np.asarray(part.base_color, F32)
        if part.colors is not None:
            c = np.asarray(part.colors, F32)[part.faces] * base
            lo, hi = c.min(axis=1), c.max(axis=1)
        else:
            lo = hi = np.broadcast_to(base, (len(t), 3))
        if part.texture is not None and part.uvs is not None:
            lo = np.zeros_like(lo)
        tris.append(t)
        lows.append(lo)
        highs.append(hi)
    return np.concatenate(tris), np.concatenate(lows), np.concatenate(highs)


def _touches(g: np.ndarray, dims: np.ndarray, chunk: int):
    """Every (cell (K, 3), triangle index (K,)) pair where a triangle of ``g`` (T, 3, 3), grid
    units, touches a cell of the ``dims`` grid, about ``chunk`` candidate pairs at a time."""
    first = np.clip(np.floor(g.min(axis=1)).astype(np.int64), 0, dims - 1)
    last = np.clip(np.floor(g.max(axis=1)).astype(np.int64), 0, dims - 1)
    span = last - first + 1
    counts = span.prod(axis=1)
    starts = np.concatenate([[0], np.cumsum(counts)])
    t0 = 0
    while t0 < len(g):
        t1 = int(np.searchsorted(starts, starts[t0] + chunk, side="right"))
        t1 = max(t1 - 1, t0 + 1)
        tri = np.repeat(np.arange(t0, t1), counts[t0:t1])
        local = np.arange(len(tri)) - np.repeat(starts[t0:t1] - starts[t0], counts[t0:t1])
        s = span[tri]
        cell = first[tri] + np.stack(
            [local % s[:, 0], (local // s[:, 0]) % s[:, 1], local // (s[:, 0] * s[:, 1])], axis=1
        )
        rel = g[tri] - (cell.astype(F32) + F32(0.5))[:, None, :]
        hit = _triangle_box_overlap(rel)
        yield cell[hit], tri[hit]
        t0 = t1


def _grid_units(triangles: np.ndarray, v: VoxelConstants) -> tuple[np.ndarray, np.ndarray]:
    """``triangles`` (T, 3, 3) world units in grid units, float32, less the degenerate ones
    (no area: no fragment on the GPU), and the mask of those kept."""
    g = ((np.asarray(triangles, np.float64) - v.origin[:3]) / v.cell_size).astype(F32)
    area = np.cross(g[:, 1] - g[:, 0], g[:, 2] - g[:, 0])
    keep = (area != 0).any(axis=1)
    return g[keep], keep


def voxelize(
    triangles: np.ndarray,
    low: np.ndarray,
    high: np.ndarray,
    v: VoxelConstants,
    chunk: int = 1 << 20,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The voxel grid of ``triangles`` (T, 3, 3) world units, as ``voxelize.*`` makes it.

    A cell is occupied when a triangle touches it (closed cell, :func:`_triangle_box_overlap`):
    the exact conservative voxelisation, which the GPU reaches by rasterising each triangle,
    widened by half a cell, on its dominant axis's plane, then testing the cells of each column
    that the triangle's plane crosses. Returns ``occupied`` (nx, ny, nz) bool and, per cell, the
    least and largest albedo (nx, ny, nz, 3) of the triangles touching it: the GPU keeps one of
    their colours, a value between the two (which one: :func:`voxel_colours`).
    """
    dims = np.asarray(v.shape)
    g, keep = _grid_units(triangles, v)
    low, high = np.asarray(low, F32)[keep], np.asarray(high, F32)[keep]
    occupied = np.zeros(tuple(dims), bool)
    lo_col = np.full((*dims, 3), np.inf, F32)
    hi_col = np.full((*dims, 3), -np.inf, F32)
    for c, tri in _touches(g, dims, chunk):
        idx = (c[:, 0], c[:, 1], c[:, 2])
        occupied[idx] = True
        for ch in range(3):
            np.minimum.at(lo_col[..., ch], idx, low[tri, ch])
            np.maximum.at(hi_col[..., ch], idx, high[tri, ch])
    return occupied, lo_col, hi_col


def voxel_counts(triangles: np.ndarray, v: VoxelConstants, chunk: int = 1 << 20) -> np.ndarray:
    """(nx, ny, nz) uint32: how many of ``triangles`` (T, 3, 3) world units touch each cell, as
    ``voxelize.frag``'s ``imageAtomicAdd`` counts them (each triangle adds 1 to every cell it
    touches; a part voxelised at its old positions with −1 takes exactly its own 1s away)."""
    dims = np.asarray(v.shape)
    g, _ = _grid_units(triangles, v)
    counts = np.zeros(tuple(dims), np.uint32)
    for c, _tri in _touches(g, dims, chunk):
        np.add.at(counts, (c[:, 0], c[:, 1], c[:, 2]), 1)
    return counts


def colour_code(albedo: np.ndarray) -> np.ndarray:
    """(...,) uint32: ``voxelize.frag``'s ``sso_colour_code`` of linear ``albedo`` (..., 3):
    bytes r, g, b (lowest first) = round(255 √albedo) (``packUnorm4x8``; llvmpipe rounds half to
    even, as ``np.rint``), byte a = r xor g xor b, its 8 bits reversed (``bitfieldReverse``)."""
    q = np.sqrt(np.clip(np.asarray(albedo, F32), F32(0.0), F32(1.0)))
    b = np.rint(q * F32(255.0)).astype(np.uint32)
    x = b[..., 0] ^ b[..., 1] ^ b[..., 2]
    key = sum(((x >> i) & 1) << (31 - i) for i in range(8))  # bit i of the byte to bit 31 - i
    return (b[..., 0] | (b[..., 1] << 8) | (b[..., 2] << 16) | key).astype(np.uint32)


def _project(p: np.ndarray, axis: np.ndarray) -> np.ndarray:
    """(K, ..., 2): points ``p`` (K, ..., 3) on the plane of ``axis`` (K,), as ``sso_project``
    (``voxelize.geom``): yz, zx or xy."""
    pick = np.array([[1, 2], [2, 0], [0, 1]])[axis]
    return np.take_along_axis(p, pick.reshape(len(axis), *[1] * (p.ndim - 2), 2), axis=-1)


def _fragment_albedo(g, colors, base, cell):
    """(K, 3) float32: ``sso_albedo`` at the fragment that writes ``cell`` (K, 3) for triangles
    ``g`` (K, 3, 3) grid units with vertex colours ``colors`` (K, 3, 3): the pixel centre of
    the cell's column on the triangle's dominant axis, its barycentric weights clamped onto the
    triangle and renormalised, the colours blended, times ``base`` (3,)."""
    n = np.cross(g[:, 1] - g[:, 0], g[:, 2] - g[:, 0])
    an = np.abs(n)
    axis = np.where(
        (an[:, 0] >= an[:, 1]) & (an[:, 0] >= an[:, 2]), 0, np.where(an[:, 1] >= an[:, 2], 1, 2)
    )
    p = _project(g, axis)
    q = _project(cell.astype(F32), axis) + F32(0.5)
    d1, d2 = p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]
    e = q - p[:, 0]
    area = d1[:, 0] * d2[:, 1] - d1[:, 1] * d2[:, 0]
    b1 = (e[:, 0] * d2[:, 1] - e[:, 1] * d2[:, 0]) / area
    b2 = (d1[:, 0] * e[:, 1] - d1[:, 1] * e[:, 0]) / area
    w = np.maximum(np.stack([F32(1.0) - b1 - b2, b1, b2], axis=1), F32(0.0))
    w = w / (w[:, 0] + w[:, 1] + w[:, 2])[:, None]
    blend = w[:, 0:1] * colors[:, 0] + w[:, 1:2] * colors[:, 1] + w[:, 2:3] * colors[:, 2]
    return (base * blend).astype(F32)


def voxel_colours(
    scene: Scene, v: VoxelConstants, chunk: int = 1 << 20
) -> tuple[np.ndarray, np.ndarray]:
    """The grid's colours as ``voxelize.frag`` makes them for ``scene``: (nx, ny, nz) uint32
    packed codes (:func:`colour_code`; 0 where no triangle touches; the bytes of
    :attr:`VoxelizePass.colours` read as little-endian uint32), each cell the largest code of
    the triangles touching it (``imageAtomicMax``: no order), and (nx, ny, nz) bool, the cells
    a textured triangle touches (its texel there, filtered at the geometry stage's mip level,
    is not modelled: their codes are not the GPU's). A part's colour is its base colour, times
    its vertex colours blended at the pixel centre of the cell's column (``sso_albedo``). A grid
    kept over a sequence of frames (``VoxelizePass``: a removal leaves its colour) holds the
    running maximum of each frame's codes (``np.maximum``)."""
    dims = np.asarray(v.shape)
    codes = np.zeros(tuple(dims), np.uint32)
    textured = np.zeros(tuple(dims), bool)
    for part in scene.parts:
        g, keep = _grid_units(np.asarray(part.positions, F32)[part.faces], v)
        base = np.asarray(part.base_color, F32)
        colors = None
        if part.colors is not None:
            colors = np.asarray(part.colors, F32)[part.faces][keep]
        for c, tri in _touches(g, dims, chunk):
            idx = (c[:, 0], c[:, 1], c[:, 2])
            if part.texture is not None and part.uvs is not None:
                textured[idx] = True
                continue
            if colors is None:
                code = np.broadcast_to(colour_code(base), len(tri))
            else:
                code = colour_code(_fragment_albedo(g[tri], colors[tri], base, c))
            np.maximum.at(codes, idx, code)
    return codes, textured
