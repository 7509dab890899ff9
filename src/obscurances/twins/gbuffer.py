"""``gbuffer.vert`` / ``gbuffer.frag`` and the G-buffer's codes (``albedo.glsl``,
``normal.glsl``)."""

from __future__ import annotations

import numpy as np

from ..camera import Camera
from ..codecs import decode_albedo, decode_normal, encode_albedo, encode_normal
from ..scene import Scene
from ..textures import sample_texture  # the one texture sampler
from ._common import F32


# Over 80 lines on purpose: a twin follows its shader's main() step by step, in one piece,
# so that the two read side by side (twins/__init__.py).
def gbuffer(
    scene: Scene,
    camera: Camera,
    size: tuple[int, int],
    smooth_normals: bool = False,
    previous: tuple[Scene, Camera] | None = None,
    cull_back_faces: bool = False,
) -> dict[str, np.ndarray]:
    """Rasterise ``scene`` like :class:`~obscurances.passes.GBufferPass`; ``cull_back_faces``
    skips the triangles that are clockwise on screen.

    Returns ``position``, ``normal``, ``albedo`` (H, W, 3) float32 (the albedo at the G-buffer's
    8 bits a channel, :func:`encode_albedo`) and ``mask`` (H, W) bool, top row first, camera
    space, with 0 on background. With ``previous`` = (the previous
    frame's scene, whose parts match ``scene``'s one to one, and its camera) also ``motion``
    (H, W, 4) as ``gbuffer.frag`` writes it with SSO_MOTION: xy = previous window position −
    current pixel centre (GL pixels, y up), z = previous view depth, w = 1 where that is > 0.
    """
    w, h = size
    view = camera.view()
    proj = camera.projection(w / h)
    if previous is not None:
        prev_parts = previous[0].parts
        prev_matrix = previous[1].projection(w / h) @ previous[1].view()
        motion = np.zeros((h, w, 4), F32)
    depth = np.full((h, w), np.inf)
    position = np.zeros((h, w, 3), F32)
    normal = np.zeros((h, w, 3), F32)
    albedo = np.zeros((h, w, 3), F32)
    xs = np.arange(w) + 0.5
    ys = np.arange(h) + 0.5  # GL window y, bottom-up
    for index, part in enumerate(scene.parts):
        cam = (view[:3, :3] @ part.positions.T.astype(np.float64)).T + view[:3, 3]
        clip = (proj @ np.c_[cam, np.ones(len(cam))].T).T
        if previous is not None:
            before = prev_parts[index].positions.astype(np.float64)
            prev_clip = (prev_matrix @ np.c_[before, np.ones(len(before))].T).T
        win = np.c_[
            (clip[:, 0] / clip[:, 3] + 1) * 0.5 * w,
            (clip[:, 1] / clip[:, 3] + 1) * 0.5 * h,
            clip[:, 2] / clip[:, 3],
        ]
        vn = (
            (view[:3, :3] @ part.smooth_normals().T.astype(np.float64)).T
            if smooth_normals
            else None
        )
        for f in part.faces.astype(np.int64):
            if (clip[f, 3] <= 0).any():
                continue
            a, b, c = win[f, :2]
            area = (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])
            if area == 0 or (cull_back_faces and area < 0):
                continue
            x0, x1 = np.clip([min(a[0], b[0], c[0]) - 0.5, max(a[0], b[0], c[0]) + 0.5], 0, w)
            y0, y1 = np.clip([min(a[1], b[1], c[1]) - 0.5, max(a[1], b[1], c[1]) + 0.5], 0, h)
            ix = np.arange(int(x0), int(np.ceil(x1)))
            iy = np.arange(int(y0), int(np.ceil(y1)))
            if ix.size == 0 or iy.size == 0:
                continue
            px, py = np.meshgrid(xs[ix], ys[iy])
            l0 = ((b[0] - px) * (c[1] - py) - (b[1] - py) * (c[0] - px)) / area
            l1 = ((c[0] - px) * (a[1] - py) - (c[1] - py) * (a[0] - px)) / area
            l2 = 1.0 - l0 - l1
            inside = (l0 >= 0) & (l1 >= 0) & (l2 >= 0)
            z = l0 * win[f[0], 2] + l1 * win[f[1], 2] + l2 * win[f[2], 2]
            gy, gx = np.meshgrid(iy, ix, indexing="ij")
            rows = h - 1 - gy  # top-row-first storage
            inside &= (z >= -1) & (z <= 1) & (z < depth[rows, gx])
            if not inside.any():
                continue
            # Perspective-correct weights: screen weights over clip w, renormalised.
            pw = np.stack([l0, l1, l2], -1) / clip[f, 3]
            pw /= pw.sum(-1, keepdims=True)
            r, g = rows[inside], gx[inside]
            wts = pw[inside]
            depth[r, g] = z[inside]
            position[r, g] = wts @ cam[f]
            fn = np.cross(cam[f[1]] - cam[f[0]], cam[f[2]] - cam[f[0]])
            fn /= np.linalg.norm(fn)
            if smooth_normals:
                nn = wts @ vn[f]
                nn /= np.linalg.norm(nn, axis=1, keepdims=True)
                front = area > 0  # counter-clockwise on screen = front facing
                normal[r, g] = nn if front else -nn
            else:
                normal[r, g] = fn if np.dot(fn, cam[f[0]]) <= 0 else -fn
            col = np.broadcast_to(part.base_color, (len(r), 3)).astype(np.float64)
            if part.colors is not None:
                col = col * (wts @ part.colors[f])
            if part.texture is not None and part.uvs is not None:
                col = col * sample_texture(part.texture, wts @ part.uvs[f])
            albedo[r, g] = col
            if previous is not None:
                pc = wts @ prev_clip[f]  # perspective-correct, like every varying
                ahead = pc[:, 3] > 0
                pw = np.where(ahead, pc[:, 3], 1.0)
                prev_x = (pc[:, 0] / pw * 0.5 + 0.5) * w
                prev_y = (pc[:, 1] / pw * 0.5 + 0.5) * h
                m = np.stack(
                    [prev_x - (gx[inside] + 0.5), prev_y - (gy[inside] + 0.5), pc[:, 3], ahead], -1
                )
                motion[r, g] = np.where(ahead[:, None], m, 0.0)
    mask = np.isfinite(depth)
    # The albedo as the G-buffer keeps it: 8 bits a channel, square-root encoded (albedo.glsl).
    albedo = np.where(mask[:, :, None], decode_albedo(encode_albedo(albedo)), F32(0))
    # The normal as the G-buffer keeps it: octahedral, in fp16 (normal.glsl).
    stored = decode_normal(encode_normal(normal[mask]).astype(np.float16))
    normal[mask] = stored
    out = {"position": position, "normal": normal, "albedo": albedo, "mask": mask}
    if previous is not None:
        out["motion"] = motion
    return out
