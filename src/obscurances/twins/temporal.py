"""``temporal.frag``: temporal accumulation of a band."""

from __future__ import annotations

import numpy as np

from ..settings import (
    TemporalConstants,
)
from ._common import F32


def camera_motion(position: np.ndarray, mask: np.ndarray, c: TemporalConstants) -> np.ndarray:
    """(h, w, 4) motion of a still scene's G-buffer level, as ``temporal.frag`` makes it with
    SSO_CAMERA_MOTION: for each covered texel's camera-space point p, with clip positions
    c' = ``reproject`` p (previous frame) and c = ``project`` p (this one), xy = (c'.xy / c'.w −
    c.xy / c.w) / ``ndc_scale`` (this level's texels), z = c'.w (the previous view depth),
    w = 1 where c'.w > 0; 0 elsewhere. The same vector :func:`gbuffer` (``previous``) and
    :func:`downsample` give a point that did not move."""
    pts = np.asarray(position, F32)
    homo = np.concatenate([pts, np.ones((*pts.shape[:-1], 1), F32)], -1)
    prev = homo @ np.asarray(c.reproject, F32).T
    now = homo @ np.asarray(c.project, F32).T
    ahead = np.asarray(mask, bool) & (prev[..., 3] > 0)
    wp = np.where(ahead, prev[..., 3], F32(1))
    wn = np.where(ahead, now[..., 3], F32(1))
    shift = (prev[..., :2] / wp[..., None] - now[..., :2] / wn[..., None]) / c.ndc_scale
    m = np.concatenate([shift, prev[..., 3:], np.ones_like(wp)[..., None]], -1)
    return np.where(ahead[..., None], m, F32(0)).astype(F32)


# Over 80 lines on purpose: a twin follows its shader's main() step by step, in one piece,
# so that the two read side by side (twins/__init__.py).
def temporal(
    band: np.ndarray,
    position: np.ndarray,
    normal: np.ndarray,
    motion: np.ndarray,
    mask: np.ndarray,
    history: np.ndarray,
    history_position: np.ndarray,
    history_normal: np.ndarray,
    c: TemporalConstants,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """One band blended with its reprojected history, as ``temporal.frag``.

    band : (h, w, 4) this frame's band; position, normal (h, w, 3), motion (h, w, 4) and mask
    (h, w): the G-buffer level it was computed on; history (h, w, 4), history_position
    (h, w, 4: xyz, history length) and history_normal (h, w, 3): what the previous frame's pass
    wrote. All top row first.

    For a covered texel P with motion (Δ, d, valid): c = P + ½ + Δ is its texel coordinate in
    the previous frame and p' = ((c · ndc_scale − 1) · unproject · d, −d) its previous
    camera-space position. Each history texel q of the 2 × 2 around c with a history weighs

        w_q = bilinear · max(0, 1 − (|(p' − h_q) · n_q| / σ)²)² · max(0, n_q · R n)^(2^S),
        σ = τ · d / focal_px,

    the history is H = clamp(Σ w_q H_q / Σ w_q, lo, hi) with lo, hi the range of ``band``
    over the (2r + 1)² texels around P (background ones hold 1), its length
    n_h = (Σ w_q n_q / Σ w_q) · min(1, Σ w_q / coverage), and with
    n = min(n_h + 1, frames) the result is (1 − 1/n) H + (1/n) band (band alone where n_h = 0).

    Returns the accumulated band (h, w, 4), the next history position (h, w, 4: p, n) and
    normal (h, w, 3: n, which the GPU keeps as the G-buffer's octahedral code); background:
    band, 0, 0.
    """
    v = np.flipud(np.asarray(band, F32))
    p = np.flipud(np.asarray(position, F32))
    nrm = np.flipud(np.asarray(normal, F32))
    mo = np.flipud(np.asarray(motion, F32))
    cover = np.flipud(np.asarray(mask, bool))
    hv = np.flipud(np.asarray(history, F32))
    hp = np.flipud(np.asarray(history_position, F32))
    hn = np.flipud(np.asarray(history_normal, F32))[..., :3]
    h, w = cover.shape
    out = v.copy()
    out_position = np.zeros((h, w, 4), F32)
    out_normal = np.zeros((h, w, 3), F32)
    py, px = np.nonzero(cover)
    current = v[py, px]
    n = nrm[py, px]

    lo, hi = current.copy(), current.copy()
    r = int(c.clamp_radius)
    for dy in range(-r, r + 1):
        for dx in range(-r, r + 1):
            qx, qy = px + dx, py + dy
            ok = ((qx >= 0) & (qy >= 0) & (qx < w) & (qy < h))[:, None]  # background too
            qx, qy = np.clip(qx, 0, w - 1), np.clip(qy, 0, h - 1)
            lo = np.where(ok, np.minimum(lo, v[qy, qx]), lo)
            hi = np.where(ok, np.maximum(hi, v[qy, qx]), hi)

    m = mo[py, px]
    valid = m[:, 3] != 0
    cx = px.astype(F32) + F32(0.5) + m[:, 0]
    cy = py.astype(F32) + F32(0.5) + m[:, 1]
    d = np.where(valid, m[:, 2], F32(1.0))  # invalid motion: any depth, no history below
    p_prev = np.stack(
        [
            (cx * F32(c.ndc_scale[0]) - F32(1.0)) * F32(c.unproject[0]) * d,
            (cy * F32(c.ndc_scale[1]) - F32(1.0)) * F32(c.unproject[1]) * d,
            -d,
        ],
        -1,
    ).astype(F32)
    rot = c.rotation[:, :3].astype(F32)
    n_prev = (n @ rot.T).astype(F32)
    inv_sigma = F32(c.focal_px) / (F32(c.tau) * d)
    tx, ty = cx - F32(0.5), cy - F32(0.5)
    ix, iy = np.floor(tx).astype(np.int64), np.floor(ty).astype(np.int64)
    fx, fy = tx - ix, ty - iy
    total = np.zeros(len(px), F32)
    summed = np.zeros((len(px), 4), F32)
    length = np.zeros(len(px), F32)
    for j in (0, 1):
        for i in (0, 1):
            qx, qy = ix + i, iy + j
            ok = valid & (qx >= 0) & (qy >= 0) & (qx < w) & (qy < h)
            qx, qy = np.clip(qx, 0, w - 1), np.clip(qy, 0, h - 1)
            tap = hp[qy, qx]
            ok &= tap[:, 3] != 0
            tn = hn[qy, qx]
            plane = np.abs(((p_prev - tap[:, :3]) * tn).sum(-1, dtype=F32)) * inv_sigma
            on_plane = np.maximum(F32(1.0) - plane * plane, F32(0.0))
            agree = np.maximum((n_prev * tn).sum(-1, dtype=F32), F32(0.0))
            for _ in range(int(c.normal_squarings)):
                agree = agree * agree
            same = (on_plane * on_plane) * agree
            bil = (fx if i else F32(1.0) - fx) * (fy if j else F32(1.0) - fy)
            wt = np.where(ok, bil * same, F32(0.0)).astype(F32)
            summed += wt[:, None] * hv[qy, qx]
            total += wt
            length += wt * tap[:, 3]
    some = total > 0
    safe = np.where(some, total, F32(1.0))
    history_value = np.where(some[:, None], summed / safe[:, None], F32(0.0))
    history_value = np.clip(history_value, lo, hi)
    cov = F32(c.coverage)
    length = np.where(some, length * (np.minimum(safe, cov) / (cov * safe)), F32(0.0)).astype(F32)
    frames = np.minimum(length + F32(1.0), F32(c.frames))
    alpha = (F32(1.0) / frames)[:, None]
    blended = (F32(1.0) - alpha) * history_value + alpha * current
    out[py, px] = np.where((length > 0)[:, None], blended, current)
    out_position[py, px] = np.c_[p[py, px], frames]
    out_normal[py, px] = n
    return np.flipud(out), np.flipud(out_position), np.flipud(out_normal)
