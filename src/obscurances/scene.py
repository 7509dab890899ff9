"""Scene data model: what the G-buffer pass draws.

A :class:`Scene` is a list of :class:`MeshPart`, one per material, each holding plain NumPy arrays
in world space. Loaders (:mod:`obscurances.loaders`) and the built-in scenes
(:mod:`obscurances.builtin`) both produce this, so the renderer and the reference tracer never see
trimesh objects.

Colour convention: every colour here is **linear** RGB in [0, 1]. Textures are kept as the 8-bit
sRGB-encoded images they were stored as; the G-buffer pass decodes them (``GL_SRGB8_ALPHA8``).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .color import srgb_to_linear
from .errors import ModelError


@dataclass(eq=False)
class MeshPart:
    """One material's triangles.

    Attributes
    ----------
    positions : (V, 3) float32, world units.
    faces : (F, 3) uint32, indices into ``positions``, counter-clockwise seen from the front.
    base_color : (3,) float32, linear RGB diffuse colour of the material.
    colors : (V, 3) float32 linear RGB per-vertex colour multiplied into ``base_color``, or None.
    uvs : (V, 2) float32 texture coordinates, origin at the image's **bottom-left** (OpenGL),
        or None.
    texture : (H, W, 4) uint8 sRGB-encoded RGBA diffuse texture, row 0 at the **top**, or None.
        Used only where ``uvs`` exist.
    normals : (V, 3) float32 unit smooth vertex normals, or None (computed on demand).
    name : material or node name, for summaries.
    """

    positions: np.ndarray
    faces: np.ndarray
    base_color: np.ndarray = field(default_factory=lambda: np.full(3, 0.8, np.float32))
    colors: np.ndarray | None = None
    uvs: np.ndarray | None = None
    texture: np.ndarray | None = None
    normals: np.ndarray | None = None
    name: str = "part"

    def __post_init__(self) -> None:
        self.positions = np.ascontiguousarray(self.positions, dtype=np.float32).reshape(-1, 3)
        self.faces = np.ascontiguousarray(self.faces, dtype=np.uint32).reshape(-1, 3)
        self.base_color = np.asarray(self.base_color, dtype=np.float32).reshape(3)
        if self.colors is not None:
            self.colors = np.ascontiguousarray(self.colors, dtype=np.float32).reshape(-1, 3)
        if self.uvs is not None:
            self.uvs = np.ascontiguousarray(self.uvs, dtype=np.float32).reshape(-1, 2)
        if self.texture is not None:
            self.texture = _rgba8(self.texture)
        if self.normals is not None:
            self.normals = np.ascontiguousarray(self.normals, dtype=np.float32).reshape(-1, 3)

    @property
    def triangle_count(self) -> int:
        return int(self.faces.shape[0])

    def used_positions(self) -> np.ndarray:
        """(U, 3) float32 positions of the vertices that some face references."""
        used = np.zeros(self.positions.shape[0], bool)
        used[self.faces.ravel()] = True
        return self.positions[used]

    def smooth_normals(self) -> np.ndarray:
        """(V, 3) float32 area-weighted vertex normals (stored ``normals`` when present)."""
        if self.normals is not None:
            return self.normals
        p = self.positions.astype(np.float64)
        f = self.faces.astype(np.int64)
        fn = np.cross(p[f[:, 1]] - p[f[:, 0]], p[f[:, 2]] - p[f[:, 0]])  # length = 2 * area
        vn = np.zeros_like(p)
        for k in range(3):
            np.add.at(vn, f[:, k], fn)
        length = np.linalg.norm(vn, axis=1, keepdims=True)
        vn = np.where(length > 0, vn / np.maximum(length, 1e-30), [0.0, 0.0, 1.0])
        self.normals = vn.astype(np.float32)
        return self.normals


@dataclass(eq=False)
class Scene:
    """A list of mesh parts in one world space, plus a name for summaries."""

    parts: list[MeshPart]
    name: str = "scene"

    @property
    def triangle_count(self) -> int:
        return sum(p.triangle_count for p in self.parts)

    def _cached(self, name: str, compute):
        """``compute()`` once per set of part arrays: the renderer asks for the bounds and the
        mean albedo every frame, and a scan of a big model's vertices costs milliseconds
        (docs/performance.md, "Measurements behind choices in the code"). Arrays are taken as
        immutable: assign new ones (the viewer's animation does) rather than writing into them."""
        key = tuple((id(p.positions), id(p.faces), id(p.colors), id(p.texture)) for p in self.parts)
        cache = self.__dict__.setdefault("_cache", {})
        if cache.get("key") != key:
            cache.clear()
            cache["key"] = key
        if name not in cache:
            cache[name] = compute()
        return cache[name]

    @property
    def bounds(self) -> np.ndarray:
        """(2, 3) float64: [[xmin, ymin, zmin], [xmax, ymax, zmax]] over all referenced vertices."""
        return self._cached("bounds", self._bounds).copy()

    def _bounds(self) -> np.ndarray:
        lo = np.full(3, np.inf)
        hi = np.full(3, -np.inf)
        for part in self.parts:
            if part.triangle_count == 0:
                continue
            used = part.used_positions()
            lo = np.minimum(lo, used.min(axis=0))
            hi = np.maximum(hi, used.max(axis=0))
        return np.stack([lo, hi])

    @property
    def mean_albedo(self) -> np.ndarray:
        """(3,) float64 area-weighted mean linear diffuse colour (textures by their mean).

        The average reflectivity that colour bleeding is measured against
        (:attr:`~obscurances.settings.SSOSettings.normalize_bleeding`).
        """
        return self._cached("mean_albedo", self._mean_albedo).copy()

    def _mean_albedo(self) -> np.ndarray:
        total, area = np.zeros(3), 0.0
        for part in self.parts:
            p = part.positions.astype(np.float64)
            f = part.faces.astype(np.int64)
            a = 0.5 * np.linalg.norm(
                np.cross(p[f[:, 1]] - p[f[:, 0]], p[f[:, 2]] - p[f[:, 0]]), axis=1
            )
            colour = np.broadcast_to(part.base_color.astype(np.float64), (len(f), 3))
            if part.colors is not None:
                colour = colour * part.colors[f].mean(axis=1)
            if part.texture is not None and part.uvs is not None:
                colour = colour * srgb_to_linear(part.texture[:, :, :3] / 255.0).mean((0, 1))
            total += (colour * a[:, None]).sum(axis=0)
            area += a.sum()
        return total / area if area > 0 else np.full(3, 0.5)

    @property
    def diagonal(self) -> float:
        """Length of the bounding-box diagonal, the scale that relative settings refer to."""
        lo, hi = self.bounds
        return float(np.linalg.norm(hi - lo))

    def validate(self) -> Scene:
        """Raise :class:`ModelError` for an empty scene, bad indices or non-finite vertices."""
        parts = [p for p in self.parts if p.triangle_count > 0]
        if not parts:
            raise ModelError(
                f"model '{self.name}' has no triangles",
                "pass a file that contains a triangle mesh (points and lines are not drawn)",
            )
        for part in parts:
            if int(part.faces.max()) >= part.positions.shape[0]:
                raise ModelError(
                    f"model '{self.name}' has face indices past its {part.positions.shape[0]} "
                    "vertices",
                    "re-export the model",
                )
            if not np.isfinite(part.used_positions()).all():
                raise ModelError(
                    f"model '{self.name}' has NaN or infinite vertex coordinates",
                    "repair or re-export the model",
                )
        if not self.diagonal > 0.0:
            raise ModelError(
                f"model '{self.name}' has zero extent (all vertices at one point)",
                "pass a model with a non-degenerate bounding box",
            )
        self.parts = parts
        return self


def _rgba8(image: np.ndarray) -> np.ndarray:
    """Coerce an (H, W), (H, W, 3) or (H, W, 4) image to contiguous (H, W, 4) uint8."""
    a = np.asarray(image)
    if a.dtype != np.uint8:
        a = np.clip(
            np.round(a.astype(np.float64) * (255.0 if a.dtype.kind == "f" else 1.0)), 0, 255
        )
        a = a.astype(np.uint8)
    if a.ndim == 2:
        a = a[:, :, None]
    if a.shape[2] == 1:
        a = np.repeat(a, 3, axis=2)
    if a.shape[2] == 2:  # luminance + alpha
        a = np.concatenate([np.repeat(a[:, :, :1], 3, axis=2), a[:, :, 1:]], axis=2)
    if a.shape[2] == 3:
        a = np.concatenate([a, np.full((*a.shape[:2], 1), 255, np.uint8)], axis=2)
    return np.ascontiguousarray(a[:, :, :4])
