"""``voxel_obscurance.frag``: the low band's far field traced through the voxel grid, times its
near field from the screen."""

from __future__ import annotations

import numpy as np

from ..settings import (
    BandConstants,
    Pattern,
    VoxelConstants,
)
from ._common import F32
from .occluder import occluder_colour
from .pattern import pattern
from .transfer import transfer


def _basis(n: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Two unit vectors completing unit ``n`` (..., 3) to an orthonormal basis: Duff, Burgess,
    Christensen, Hery, Kensler, Liani, Villemin, "Building an Orthonormal Basis, Revisited"
    (JCGT 6(1), 2017), branch-free; ``sso_basis`` in the shader."""
    sign = np.where(n[:, 2] >= 0, F32(1.0), F32(-1.0))
    a = F32(-1.0) / (sign + n[:, 2])
    b = n[:, 0] * n[:, 1] * a
    t = np.stack([1 + sign * n[:, 0] * n[:, 0] * a, sign * b, -sign * n[:, 0]], axis=1)
    s = np.stack([b, sign + n[:, 1] * n[:, 1] * a, -n[:, 1]], axis=1)
    return t.astype(F32), s.astype(F32)


def _march(g0, d, grid, dims, t_min, t_max, steps):
    """First occupied cell along rays from ``g0`` (R, 3) in the directions ``d`` (R, 3), grid
    units, from ``t_min`` up to ``t_max``: (hit (R,) bool, t (R,), cell (R, 3)). A 3-D DDA
    (Amanatides & Woo,
    "A Fast Voxel Traversal Algorithm for Ray Tracing", Eurographics 1987) from where the ray
    enters the grid; ``sso_march`` in the shader."""
    d = np.where(np.abs(d) < F32(1e-12), F32(1e-12), d).astype(F32)
    inv = (F32(1.0) / d).astype(F32)
    fd = dims.astype(F32)
    ta, tb = -g0 * inv, (fd - g0) * inv
    t0 = np.maximum(np.minimum(ta, tb).max(axis=1), F32(t_min))
    t1 = np.minimum(np.maximum(ta, tb).min(axis=1), F32(t_max))
    pos = g0 + d * t0[:, None]
    cell = np.clip(np.floor(pos).astype(np.int64), 0, dims - 1)
    positive = d > 0
    t_next = ((cell + positive).astype(F32) - g0) * inv
    t_delta = np.abs(inv)
    step = np.where(positive, 1, -1)
    t = t0.copy()
    live = t0 < t1
    hit = np.zeros(len(g0), bool)
    for _ in range(steps):
        occ = grid[cell[:, 0], cell[:, 1], cell[:, 2]]
        hit |= live & occ
        live &= ~occ
        ax = np.where(
            (t_next[:, 0] <= t_next[:, 1]) & (t_next[:, 0] <= t_next[:, 2]),
            0,
            np.where(t_next[:, 1] <= t_next[:, 2], 1, 2),
        )
        r = np.arange(len(g0))
        t = np.where(live, t_next[r, ax], t)
        cell[r, ax] += np.where(live, step[r, ax], 0)
        t_next[r, ax] += np.where(live, t_delta[r, ax], 0)
        inside = ((cell >= 0) & (cell < dims)).all(axis=1)
        live &= inside & (t < t1)
        cell = np.clip(cell, 0, dims - 1)
    return hit, t, cell


def voxel_obscurance(
    position: np.ndarray,
    normal: np.ndarray,
    mask: np.ndarray,
    voxels: np.ndarray,
    c: BandConstants,
    v: VoxelConstants,
    near: np.ndarray | None = None,
) -> np.ndarray:
    """The low band traced through the voxel grid, as ``voxel_obscurance.frag`` computes it.

    ``position``, ``normal`` (H, W, 3) camera space, ``mask`` (H, W), top row first (the low
    band's G-buffer level); ``voxels`` (nx, ny, nz, 4) float32 as the grid's texture holds it:
    rgb = √albedo, a = 1 where occupied. Per pixel, ``c.samples`` cosine-weighted directions
    (the band's disk kernel turned by the sample pattern and lifted to the hemisphere: Malley's
    method), each marched from ``v.start`` cells out along the normal, counting cells from
    ``v.far_start`` cells along the ray (the far field) up to d_max: the first
    occupied cell gives ρ(d / d_max) × its colour, d from P to where the ray enters it plus half
    a cell (where a surface lies in its cell is unknown: the middle on average), none gives 1
    (open), a
    direction outside the limit angle gives 1. Returns (H, W, 4): rgb with colour bleeding,
    a scalar, 1 = open. With ``v.far_start`` > 0 the result is multiplied by ``near``
    (H, W, 4), the near field (the screen estimator's band, :func:`settings.near_constants`).
    """
    pos = np.flipud(np.asarray(position, F32))
    nrm = np.flipud(np.asarray(normal, F32))
    cover = np.flipud(np.asarray(mask, bool))
    out = np.ones((*cover.shape, 4), F32)
    py, px = np.nonzero(cover)
    m = np.asarray(v.to_world, F32)
    pw = pos[py, px] @ m[:, :3].T + m[:, 3]
    nw = nrm[py, px] @ m[:, :3].T
    nw = nw / np.linalg.norm(nw, axis=1, keepdims=True)
    gp = (pw - v.origin[:3]) / F32(v.cell_size)
    g0 = gp + nw * F32(v.start)
    tan, bit = _basis(nw)
    pat = pattern(px, py, c)
    dims = np.asarray(v.shape)
    grid = voxels[..., 3] > 0.5
    t_max = F32(c.d_max / v.cell_size)
    total = np.zeros((len(px), 4), F32)
    for i, row in enumerate(c.kernel.astype(F32)):
        k = np.broadcast_to(row[:2], (len(px), 2))
        if c.pattern != Pattern.TILE:  # the radius jittered within its ring i, as obscurance
            u = row[3] + pat[:, 2]
            t = (F32(i) + (u - np.floor(u))) / F32(c.samples)
            k = k * np.sqrt(t / row[2])[:, None]
        ox = pat[:, 0] * k[:, 0] - pat[:, 1] * k[:, 1]
        oy = pat[:, 1] * k[:, 0] + pat[:, 0] * k[:, 1]
        cz = np.sqrt(np.maximum(F32(0.0), 1 - ox * ox - oy * oy))
        d = tan * ox[:, None] + bit * oy[:, None] + nw * cz[:, None]
        hit, t, cell = _march(g0, d.astype(F32), grid, dims, F32(v.far_start), t_max, v.steps)
        hit &= cz >= F32(c.cos_limit)
        entry = g0 + d * t[:, None] - gp
        dist = np.sqrt((entry * entry).sum(axis=1, dtype=F32)) + F32(0.5)
        rho = transfer(np.where(hit, np.minimum(dist / t_max, 1), 0).astype(F32), c.transfer)
        sq = voxels[cell[:, 0], cell[:, 1], cell[:, 2], :3]
        col = occluder_colour(sq * sq, c.albedo_scale[:3], c.bleeding)
        total += np.where(hit[:, None], np.c_[rho[:, None] * col, rho], 1).astype(F32)
    out[py, px] = total / F32(c.samples)
    if v.far_start > 0:  # the shader's last line: background pixels returned before it
        out[py, px] *= np.flipud(np.asarray(near, F32))[py, px]
    return np.flipud(out)


def voxel_view(
    inv_projection: np.ndarray, size: tuple[int, int], voxels: np.ndarray, v: VoxelConstants
) -> tuple[np.ndarray, np.ndarray]:
    """The viewer's grid mode (``view.frag``'s ``view_grid``): per pixel of a ``size`` (W, H)
    window, the camera's ray (``inv_projection``, (4, 4); ``v.to_world`` the camera's inverse
    view) marched through the grid ``voxels`` (as :func:`voxel_obscurance` takes it) to its
    first occupied cell. Returns (linear rgb (H, W, 3) float32: the cell's albedo times 0.8,
    1.0 or 0.6 by the x, y or z face the ray entered, 0 where it meets none; hit (H, W) bool),
    top row first."""
    w, h = size
    ys, xs = np.mgrid[0:h, 0:w]
    ndc = np.stack([2 * (xs + 0.5) / w - 1, 2 * (ys + 0.5) / h - 1, np.ones_like(xs, float)], -1)
    q = np.c_[ndc.reshape(-1, 3), np.ones(w * h)].astype(F32) @ np.asarray(inv_projection, F32).T
    dc = q[:, :3] / q[:, 3:]
    dc /= np.linalg.norm(dc, axis=1, keepdims=True)
    m = np.asarray(v.to_world, F32)
    d = dc @ m[:, :3].T
    d = (d / np.linalg.norm(d, axis=1, keepdims=True)).astype(F32)
    g0 = np.broadcast_to((m[:, 3] - v.origin[:3]) / F32(v.cell_size), d.shape).astype(F32)
    dims = np.asarray(v.shape)
    hit, t, cell = _march(g0, d, voxels[..., 3] > 0.5, dims, F32(0), F32(1e30), int(dims.sum()) + 2)
    e = g0 + d * t[:, None] - cell
    gap = np.minimum(e, 1 - e)
    first = (gap[:, 0] <= gap[:, 1]) & (gap[:, 0] <= gap[:, 2])
    axis = np.where(first, 0, np.where(gap[:, 1] <= gap[:, 2], 1, 2))
    shade = np.array([0.8, 1.0, 0.6], F32)[axis]
    sq = voxels[cell[:, 0], cell[:, 1], cell[:, 2], :3]
    rgb = np.where(hit[:, None], sq * sq * shade[:, None], 0).astype(F32)
    return np.flipud(rgb.reshape(h, w, 3)), np.flipud(hit.reshape(h, w))
