"""Ray intersectors for the reference (Embree through embreex): the scene's triangles
(:class:`SceneTracer`), or the G-buffer's depth as a height field (:class:`HeightfieldTracer`),
and the colour of what a ray hits, sampled as the G-buffer's albedo rule does
(:func:`sample_texture`). :mod:`obscurances.trace` uses them; the definitions are in its
docstring.
"""

from __future__ import annotations

import time

import numpy as np

from .errors import ObscuranceError
from .scene import Scene
from .textures import sample_texture

#: Height field: a G-buffer triangle whose corners' depths differ by more than this ratio is a
#: silhouette and is not built.
HEIGHTFIELD_DEPTH_RATIO = 1.05


def _embree():
    try:
        from embreex import mesh_construction, rtcore_scene
    except ImportError as exc:
        raise ObscuranceError(
            f"the ray-traced reference needs embreex, which is not importable ({exc})",
            "install the 'reference' extra: pip install 'obscurances[reference]'",
        ) from None
    return rtcore_scene, mesh_construction


# ----------------------------------------------------------------------------------------------
# Intersectors
# ----------------------------------------------------------------------------------------------
class _EmbreeMesh:
    """One Embree scene over a single triangle mesh; ``intersect`` is safe from several threads."""

    def __init__(self, vertices: np.ndarray, faces: np.ndarray):
        rtcore_scene, mesh_construction = _embree()
        self.vertices = np.ascontiguousarray(vertices, np.float32)
        self.faces = np.ascontiguousarray(faces, np.int32)
        start = time.perf_counter()
        self._scene = rtcore_scene.EmbreeScene()
        self._mesh = mesh_construction.TriangleMesh(self._scene, self.vertices, self.faces)
        # The first query commits (builds the BVH): do it here, single-threaded.
        self._scene.run(np.zeros((1, 3), np.float32), np.array([[0, 0, 1]], np.float32), output=1)
        self.build_seconds = time.perf_counter() - start

    def hits(self, origins: np.ndarray, directions: np.ndarray, tfar: float):
        """Nearest hits: (distance, inf where none), primitive id, barycentrics u, v."""
        n = origins.shape[0]
        out = self._scene.run(
            np.ascontiguousarray(origins, np.float32),
            np.ascontiguousarray(directions, np.float32),
            dists=np.full(n, tfar, np.float32),
            output=1,
        )
        prim = out["primID"]
        dist = np.where(prim >= 0, out["tfar"], np.float32(np.inf))
        return dist, prim, out["u"], out["v"]


class _Tracer:
    """What the estimator asks of a tracer: nearest ``hits`` and their ``colors``; ``mesh`` is
    the one Embree mesh it traces against."""

    mesh: _EmbreeMesh
    triangle_count: int

    @property
    def build_seconds(self) -> float:
        return self.mesh.build_seconds

    def hits(self, origins: np.ndarray, directions: np.ndarray, tfar: float):
        return self.mesh.hits(origins, directions, tfar)

    def colors(self, prim: np.ndarray, u: np.ndarray, v: np.ndarray) -> np.ndarray:
        raise NotImplementedError


class SceneTracer(_Tracer):
    """The whole scene as one Embree mesh, with a per-triangle part index for hit colours.

    ``colors(prim, u, v)`` is the linear diffuse colour R(Q) at Embree barycentrics
    (Q = (1 − u − v)·p0 + u·p1 + v·p2).
    """

    def __init__(self, scene: Scene):
        parts = [p for p in scene.parts if p.triangle_count > 0]
        self.parts = parts
        self.diagonal = scene.diagonal
        self.mean_albedo = np.asarray(scene.mean_albedo, np.float64)
        v_off = np.cumsum([0] + [p.positions.shape[0] for p in parts])
        self.face_offset = np.cumsum([0] + [p.triangle_count for p in parts])
        vertices = np.concatenate([p.positions for p in parts])
        faces = np.concatenate(
            [p.faces.astype(np.int64) + o for p, o in zip(parts, v_off[:-1], strict=True)]
        )
        self.tri_part = np.repeat(
            np.arange(len(parts), dtype=np.int32), [p.triangle_count for p in parts]
        )
        self.base = np.array([p.base_color for p in parts], np.float32)
        self.tri_base = np.take(self.base, self.tri_part, axis=0)  # (F, 3)
        # Parts whose colour varies over the surface need barycentrics; the rest are a lookup.
        self.varying = [
            k
            for k, p in enumerate(parts)
            if p.colors is not None or (p.texture is not None and p.uvs is not None)
        ]
        self.mesh = _EmbreeMesh(vertices, faces)
        self.triangle_count = int(faces.shape[0])

    def colors(self, prim: np.ndarray, u: np.ndarray, v: np.ndarray) -> np.ndarray:
        out = np.take(self.tri_base, prim, axis=0)
        if not self.varying:
            return out
        part = np.take(self.tri_part, prim)
        for k in self.varying:
            sel = np.nonzero(part == k)[0]
            if sel.size == 0:
                continue
            p = self.parts[k]
            f = p.faces[prim[sel] - self.face_offset[k]].astype(np.int64)
            w = _weights(u[sel], v[sel])
            col = out[sel]
            if p.colors is not None:
                col = col * _interp(p.colors, f, w)
            if p.texture is not None and p.uvs is not None:
                col = col * sample_texture(p.texture, _interp(p.uvs, f, w))
            out[sel] = col
        return out


class HeightfieldTracer(_Tracer):
    """The G-buffer's visible surfaces as a triangle mesh (see the module docstring)."""

    def __init__(
        self,
        world_position: np.ndarray,
        depth: np.ndarray,
        albedo: np.ndarray,
        mask: np.ndarray,
        diagonal: float,
        mean_albedo: np.ndarray | None = None,
        max_depth_ratio: float = HEIGHTFIELD_DEPTH_RATIO,
    ):
        faces = heightfield_faces(world_position, depth, mask, max_depth_ratio)
        if faces.shape[0] == 0:  # nothing to hit: a degenerate triangle far away keeps Embree happy
            faces = np.zeros((1, 3), np.int64)
        self.vertex_albedo = np.asarray(albedo, np.float32).reshape(-1, 3)
        self.faces = faces
        self.diagonal = float(diagonal)
        if mean_albedo is None:
            mean_albedo = np.asarray(albedo, np.float64)[np.asarray(mask, bool)].mean(axis=0)
        self.mean_albedo = np.asarray(mean_albedo, np.float64)
        self.mesh = _EmbreeMesh(np.asarray(world_position, np.float32).reshape(-1, 3), faces)
        self.triangle_count = int(faces.shape[0])

    def colors(self, prim, u, v):
        return _interp(self.vertex_albedo, self.faces[prim], _weights(u, v))


def heightfield_faces(
    world_position: np.ndarray,
    depth: np.ndarray,
    mask: np.ndarray,
    max_depth_ratio: float = HEIGHTFIELD_DEPTH_RATIO,
) -> np.ndarray:
    """(T, 3) int64 triangles over pixel indices (row-major) of a depth buffer.

    Each 2×2 block of pixels gives two triangles, split along the block's shorter 3-D diagonal;
    a triangle is kept when its three pixels are covered and max depth / min depth ≤
    ``max_depth_ratio``.
    """
    h, w = mask.shape
    if h < 2 or w < 2:
        return np.zeros((0, 3), np.int64)
    idx = np.arange(h * w).reshape(h, w)
    a, b = idx[:-1, :-1].ravel(), idx[:-1, 1:].ravel()  # top-left, top-right
    c, d = idx[1:, :-1].ravel(), idx[1:, 1:].ravel()  # bottom-left, bottom-right
    pos = np.asarray(world_position, np.float64).reshape(-1, 3)
    z = np.asarray(depth, np.float64).ravel()
    cover = np.asarray(mask, bool).ravel()
    diag_ad = np.linalg.norm(pos[a] - pos[d], axis=1)
    diag_bc = np.linalg.norm(pos[b] - pos[c], axis=1)
    split_ad = diag_ad <= diag_bc
    t1 = np.where(split_ad[:, None], np.c_[a, c, d], np.c_[a, c, b])
    t2 = np.where(split_ad[:, None], np.c_[a, d, b], np.c_[b, c, d])
    tris = np.concatenate([t1, t2])
    ok = cover[tris].all(axis=1)
    zt = np.where(ok[:, None], z[tris], 1.0)
    ok &= zt.min(axis=1) > 0
    ok &= zt.max(axis=1) <= max_depth_ratio * np.maximum(zt.min(axis=1), 1e-30)
    return tris[ok].astype(np.int64)


def _weights(u: np.ndarray, v: np.ndarray) -> np.ndarray:
    u = u.astype(np.float32)
    v = v.astype(np.float32)
    return np.stack([1.0 - u - v, u, v], axis=-1)


def _interp(values: np.ndarray, faces: np.ndarray, w: np.ndarray) -> np.ndarray:
    return np.einsum("nk,nkc->nc", w, np.take(values, faces, axis=0)).astype(np.float32)
