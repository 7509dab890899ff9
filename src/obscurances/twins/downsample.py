"""``downsample.frag``: the G-buffer at the smaller sizes the bands ask for."""

from __future__ import annotations

import numpy as np

from ._common import F32


def downsample(
    position: np.ndarray,
    normal: np.ndarray,
    albedo: np.ndarray,
    mask: np.ndarray,
    k: int,
    motion: np.ndarray | None = None,
) -> dict[str, np.ndarray]:
    """The G-buffer at 1/k size, as ``downsample.frag``: per k x k block (aligned to the
    bottom-left, like GL's pixels) the covered texel nearest to the camera, first in scan order
    (rows bottom-up, then left to right) on ties; background where the block has none.

    Returns ``position``, ``normal``, ``albedo`` (h, w, 3) and ``mask`` (h, w), top row first,
    with h = ceil(H / k), w = ceil(W / k). With the full-size ``motion`` (H, W, 4) of
    :func:`gbuffer` also ``motion`` (h, w, 4): the chosen texel's, xy its displacement in level
    texels (full-size motion / k), z and w as is (SSO_MOTION).
    """
    gl = [np.flipud(np.asarray(a, F32)) for a in (position, normal, albedo)]
    cover = np.flipud(np.asarray(mask, bool))
    h, w = cover.shape
    lh, lw = -(-h // k), -(-w // k)
    # Pad to whole blocks with background, then list each block's texels in scan order.
    depth = np.where(cover, -gl[0][:, :, 2], np.inf)
    depth = np.pad(depth, ((0, lh * k - h), (0, lw * k - w)), constant_values=np.inf)
    blocks = depth.reshape(lh, k, lw, k).transpose(0, 2, 1, 3).reshape(lh, lw, k * k)
    best = np.argmin(blocks, axis=2)  # first minimum = first in scan order
    found = np.isfinite(np.take_along_axis(blocks, best[..., None], 2)[..., 0])
    by, bx = np.divmod(best, k)
    rows = np.minimum(np.arange(lh)[:, None] * k + by, h - 1)
    cols = np.minimum(np.arange(lw)[None, :] * k + bx, w - 1)
    out = {
        name: np.flipud(np.where(found[..., None], a[rows, cols], 0).astype(F32))
        for name, a in zip(("position", "normal", "albedo"), gl, strict=True)
    }
    out["mask"] = np.flipud(found)
    if motion is not None:
        m = np.flipud(np.asarray(motion, F32))[rows, cols]
        # The point's own displacement, not its previous position less this texel's centre:
        # the level's history holds each texel's value at the texel (downsample.frag says why).
        kk = F32(k)
        level = np.stack([m[..., 0] / kk, m[..., 1] / kk, m[..., 2], m[..., 3]], -1)
        valid = (found & (m[..., 3] != 0))[..., None]
        out["motion"] = np.flipud(np.where(valid, level, 0).astype(F32))
    return out
