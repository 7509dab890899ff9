"""GPU constants: std140 uniform blocks declared once in Python (:class:`UniformBlock`): the bytes
the shaders read and the GLSL declaration they include.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import ClassVar

import numpy as np

from .fields import Combine, Estimator, Falloff, Pattern, Transfer
from .patterns import ROTATION_TILE, filter_plateau

# --------------------------------------------------------------------------------------------
# std140 uniform blocks, declared once in Python
# --------------------------------------------------------------------------------------------

_STD140 = {  # glsl type: (base alignment, size) in bytes, for scalars and vectors
    "float": (4, 4),
    "int": (4, 4),
    "uint": (4, 4),
    "uvec2": (8, 8),
    "vec2": (8, 8),
    "vec3": (16, 12),
    "vec4": (16, 16),
}


@dataclass(frozen=True)
class UniformBlock:
    """Base class of packed constants: a std140 block whose layout is the class's ``LAYOUT``.

    ``LAYOUT`` lists ``(glsl_type, field_name)``; an array is ``("vec4[]", name)`` with its length
    taken from the value. :meth:`pack` writes the bytes for ``Buffer.write``; :meth:`glsl` writes
    the matching GLSL declaration, injected into the shader as an include, so the two sides cannot
    drift.
    """

    BLOCK: ClassVar[str] = ""
    LAYOUT: ClassVar[tuple[tuple[str, str], ...]] = ()

    def _layout(self) -> list[tuple[str, str, int, int, int]]:
        """(type, name, offset, stride, count) per member, std140 rules."""
        out, offset = [], 0
        for gtype, name in self.LAYOUT:
            if gtype.endswith("[]"):
                base = gtype[:-2]
                count = len(getattr(self, name))
                align = stride = 16  # std140: array elements are rounded up to vec4
            else:
                base, count = gtype, 1
                align, stride = _STD140[gtype]
            offset = (offset + align - 1) // align * align
            out.append((base, name, offset, stride, count))
            offset += stride * count
        return out

    def nbytes(self) -> int:
        last = self._layout()[-1]
        end = last[2] + last[3] * last[4]
        return (end + 15) // 16 * 16

    def pack(self) -> bytes:
        buf = bytearray(self.nbytes())
        for base, name, offset, stride, count in self._layout():
            value = np.asarray(getattr(self, name))
            dtype = {"i": np.int32, "u": np.uint32}.get(base[0], np.float32)
            comps = _STD140[base][1] // 4
            rows = value.reshape(count, comps).astype(dtype)
            for i in range(count):
                buf[offset + i * stride : offset + i * stride + comps * 4] = rows[i].tobytes()
        return bytes(buf)

    def glsl(self) -> str:
        lines = [f"layout(std140, binding = 0) uniform {self.BLOCK} {{"]
        arrays = {name for gtype, name in self.LAYOUT if gtype.endswith("[]")}
        for base, name, _offset, _stride, count in self._layout():
            lines.append(
                f"    {base} {name}[{count}];" if name in arrays else f"    {base} {name};"
            )
        lines.append("};")
        return "\n".join(lines) + "\n"


@dataclass(frozen=True)
class BandConstants(UniformBlock):
    """Packed constants of one band's obscurance pass.

    Read by ``obscurance.frag`` and ``reference.obscurance``.

    ``kernel`` rows are (x, y, t, u): a sample offset in the unit disk, t = r² and u its jitter
    within its equal-area ring (:func:`sample_kernel`); ``rotation`` rows are (cos, sin, 0, 0) of
    the per-pixel rotation of the ``tile`` pattern, indexed by ``(x % tile) + tile * (y % tile)``
    in GL pixel coordinates (origin bottom-left). ``pattern_key`` (uint32 x 2) makes the ``hash``
    and ``ign`` patterns differ per seed and band (:func:`pattern_key`).
    """

    BLOCK: ClassVar[str] = "BandConstants"
    LAYOUT: ClassVar[tuple[tuple[str, str], ...]] = (
        ("float", "focal_px"),
        ("float", "radius_scale"),
        ("float", "min_radius_px"),
        ("float", "max_radius_px"),
        ("float", "d_max"),
        ("float", "cos_limit"),
        ("float", "bias"),
        ("float", "bleeding"),
        ("uvec2", "pattern_key"),
        ("float", "inv_thickness"),
        ("float", "log_depth_ratio"),
        ("vec4", "albedo_scale"),
        ("vec4[]", "kernel"),
        ("vec4[]", "rotation"),
    )
    focal_px: float
    radius_scale: float
    min_radius_px: float
    max_radius_px: float
    d_max: float
    cos_limit: float
    bias: float
    bleeding: float
    albedo_scale: np.ndarray  # (4,) float32: occluder colour multiplier, 1 / mean albedo or 1
    kernel: np.ndarray  # (samples, 4) float32
    rotation: np.ndarray  # (tile * tile, 4) float32
    transfer: Transfer = Transfer.SQRT
    estimator: Estimator = Estimator.PAPER
    pattern: Pattern = Pattern.TILE
    pattern_key: np.ndarray = field(default_factory=lambda: np.zeros(2, np.uint32))
    # The horizon estimator's (horizon.frag): 1 / (thickness in world units), 0 for solid
    # occluders; ln of the largest depth ratio of one surface per band pixel; the loop counts.
    inv_thickness: float = 0.0
    log_depth_ratio: float = 0.0
    thick: bool = True
    slices: int = 2
    steps: int = 4
    falloff: Falloff = Falloff.OWN  # the peers' (settings.peers): a #define

    @property
    def samples(self) -> int:
        return int(self.kernel.shape[0])

    @property
    def tile(self) -> int:
        return round(math.sqrt(self.rotation.shape[0]))


@dataclass(frozen=True)
class CombineConstants(UniformBlock):
    """Packed constants of the combination pass (``combine.frag``, ``reference.combine``).

    ``weights``: per band (low, mid, high, unused), 0 for a disabled band. ``scales``: each band's
    resolution divisor k. Upsampling a band of k > 1 weighs the 2x2 nearest band texels by
    bilinear weight x max(1 - (plane distance / sigma)^2, 0)^2 (Tukey's biweight), the plane
    distance being a texel's distance from the pixel's tangent plane and
    sigma = tau * k * depth / focal_px, the width of tau band texels at the pixel's depth. When
    no texel of the 2x2 gets weight, the texel of the surrounding 4x4 nearest the plane is used.
    """

    BLOCK: ClassVar[str] = "CombineConstants"
    LAYOUT: ClassVar[tuple[tuple[str, str], ...]] = (
        ("vec4", "weights"),
        ("vec4", "scales"),
        ("float", "focal_px"),
        ("float", "tau"),
    )
    weights: np.ndarray  # (4,) float32
    scales: np.ndarray  # (4,) float32
    focal_px: float
    tau: float = 0.0
    mode: Combine = Combine.PRODUCT


@dataclass(frozen=True)
class FilterConstants(UniformBlock):
    """Packed constants of one band's edge-aware filter (``filter.frag``, ``reference.filter``).

    ``focal_px`` is the band's own (pixels per world unit at depth 1 at the band's size), so
    ``tau * depth / focal_px`` is the world width of ``tau`` band texels at that depth: a
    neighbour farther than that from P's tangent plane gets no weight. ``ridge`` (tap²) damps
    the slope of the local least-squares line. ``radius`` (taps each side, per axis),
    ``normal_squarings`` (the normal weight is max(0, n·n_q) to the power 2^normal_squarings) and
    ``plateau`` (the spatial weights are min(R + 1 − |o|, plateau), from ``radius`` and the
    rotation ``tile`` by :func:`filter_plateau`) are counts, hence ``#define`` s
    (:func:`filter_defines`).
    """

    BLOCK: ClassVar[str] = "FilterConstants"
    LAYOUT: ClassVar[tuple[tuple[str, str], ...]] = (
        ("float", "focal_px"),
        ("float", "tau"),
        ("float", "ridge"),
    )
    focal_px: float
    tau: float
    radius: int
    ridge: float = 0.25
    normal_squarings: int = 3
    tile: int = field(default_factory=lambda: ROTATION_TILE)

    @property
    def plateau(self) -> int:
        return filter_plateau(self.radius, self.tile)


@dataclass(frozen=True)
class TemporalConstants(UniformBlock):
    """Packed constants of one band's temporal accumulation (``temporal.frag``,
    ``reference.temporal``), at the band's own size (1/k of the image).

    ``rotation`` rows (3 x vec4, w unused) turn a current camera-space direction into the
    previous frame's camera space (R_prev R_curᵀ), for comparing normals. A texel coordinate c
    of the band's level (texel units, origin at the bottom-left corner) and a previous view depth
    d give the previous camera-space point ((c · ndc_scale − 1) · unproject · d, −d):
    ``ndc_scale`` = 2k / (W, H) of the full image, ``unproject`` = (1 / P₀₀, 1 / P₁₁) of the
    previous projection (a symmetric frustum, as :meth:`Camera.projection` makes).
    ``focal_px`` is the band's own, so ``tau * depth / focal_px`` is the world width of ``tau``
    band texels: a history texel farther than that from its tangent plane is another surface.
    ``coverage``: the part of the 2 x 2 history footprint that must be P's surface for the
    history to keep its whole length (less: proportionally shorter).
    ``reproject`` and ``project`` (4 x vec4, the matrices' rows) take a current camera-space
    point to the previous frame's clip space and to this frame's: with ``camera_motion`` (a
    still scene, no motion target) the pass makes P's motion from them.
    ``frames`` (the history cap N), ``normal_squarings`` and ``clamp_radius`` are counts and
    ``camera_motion`` a switch, hence ``#define`` s (:func:`temporal_defines`).
    """

    BLOCK: ClassVar[str] = "TemporalConstants"
    LAYOUT: ClassVar[tuple[tuple[str, str], ...]] = (
        ("vec4[]", "rotation"),
        ("vec4[]", "reproject"),
        ("vec4[]", "project"),
        ("vec2", "ndc_scale"),
        ("vec2", "unproject"),
        ("float", "focal_px"),
        ("float", "tau"),
        ("float", "coverage"),
    )
    rotation: np.ndarray  # (3, 4) float32
    reproject: np.ndarray  # (4, 4) float32
    project: np.ndarray  # (4, 4) float32
    ndc_scale: np.ndarray  # (2,) float32
    unproject: np.ndarray  # (2,) float32
    focal_px: float
    tau: float
    coverage: float
    frames: int
    normal_squarings: int = 3
    clamp_radius: int = 1
    camera_motion: bool = False


@dataclass(frozen=True)
class CompositeConstants(UniformBlock):
    """Packed constants of the composite pass (linear RGB, camera-space light direction)."""

    BLOCK: ClassVar[str] = "CompositeConstants"
    LAYOUT: ClassVar[tuple[tuple[str, str], ...]] = (
        ("vec4", "ambient"),
        ("vec4", "direct"),
        ("vec4", "light_dir"),
        ("vec4", "background"),
    )
    ambient: np.ndarray  # (4,): ambient colour x intensity, 0
    direct: np.ndarray  # (4,): light colour x intensity, 0
    light_dir: np.ndarray  # (4,): unit direction toward the light, 0
    background: np.ndarray  # (4,): background colour, 1


@dataclass(frozen=True)
class VoxelConstants(UniformBlock):
    """Packed constants of the voxel grid (``voxelize.*``, ``voxel_obscurance.frag``; twins
    ``reference.voxelize``, ``reference.voxel_obscurance``).

    ``to_world`` rows (3 x vec4) take a camera-space point (x, y, z, 1) to world space (the
    inverse view); ``origin`` (xyz) is the grid's lowest corner in world units, ``dims`` (xyz)
    its cells per axis, ``cell_size`` a cell's side. Rays start ``start`` cells (one cell diagonal,
    √3) out along P's normal, so that they leave the cells of P's own surface, count hits from
    ``far_start`` cells along the ray on (the far field; the near field is the screen's), and
    march at most ``steps`` cells (the DDA's loop bound, a ``#define``).
    """

    BLOCK: ClassVar[str] = "VoxelConstants"
    LAYOUT: ClassVar[tuple[tuple[str, str], ...]] = (
        ("vec4[]", "to_world"),
        ("vec4", "origin"),
        ("vec4", "dims"),
        ("float", "cell_size"),
        ("float", "start"),
        ("float", "far_start"),
    )
    to_world: np.ndarray  # (3, 4) float32
    origin: np.ndarray  # (4,) float32
    dims: np.ndarray  # (4,) float32, whole numbers
    cell_size: float
    start: float = math.sqrt(3.0)
    far_start: float = 0.0
    steps: int = 1

    @property
    def shape(self) -> tuple[int, int, int]:
        return tuple(int(d) for d in self.dims[:3])


@dataclass(frozen=True)
class PeerConstants(UniformBlock):
    """Packed constants of the peer estimators (``ssao.frag``, ``hbao.frag``, ``sao.frag``,
    ``gtao.frag`` and their twins), made from a band's constants by
    :func:`~obscurances.settings.peers.peer_constants`; each shader reads its own.

    ``sphere`` rows (x, y, z, 0): Crytek SSAO's points in the unit ball; ``ssao_scale`` its
    accessibility's multiplier. ``angle_bias``: HBAO's tangent bias, radians. ``sao_*``: Alchemy
    AO's intensity, bias (world units) and epsilon (world units squared). ``falloff_mul`` and
    ``falloff_add``: GTAO's linear falloff weight clamp(d * mul + add, 0, 1) (d in world
    units); ``thickness_blend``: its thickness heuristic's step.
    """

    BLOCK: ClassVar[str] = "PeerConstants"
    LAYOUT: ClassVar[tuple[tuple[str, str], ...]] = (
        ("float", "ssao_scale"),
        ("float", "angle_bias"),
        ("float", "sao_intensity"),
        ("float", "sao_bias"),
        ("float", "sao_epsilon"),
        ("float", "falloff_mul"),
        ("float", "falloff_add"),
        ("float", "thickness_blend"),
        ("vec4[]", "sphere"),
    )
    sphere: np.ndarray  # (samples, 4) float32
    ssao_scale: float
    angle_bias: float
    sao_intensity: float
    sao_bias: float
    sao_epsilon: float
    falloff_mul: float
    falloff_add: float
    thickness_blend: float
