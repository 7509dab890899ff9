"""Pure functions from settings to GPU constants and shader #defines: the one place a setting
becomes a number the GPU reads.
"""

from __future__ import annotations

import dataclasses
import enum
import math

import numpy as np

from .fields import BANDS, Combine, Estimator, LowSource, Pattern, Transfer
from .options import SSOSettings
from .patterns import (
    PCG_INCREMENT,
    PCG_MULTIPLIER,
    ROTATION_TILE,
    ign_fixed_point,
    pattern_key,
    rotation_tile,
    sample_kernel,
)
from .tuned import (
    FILTER_NORMAL_SQUARINGS,
    FILTER_RIDGE,
    FILTER_TAU,
    MIN_MEAN_ALBEDO,
    SURFACE_DEPTH_RATIO,
    TEMPORAL_CLAMP_RADIUS,
    TEMPORAL_COVERAGE,
    TEMPORAL_NORMAL_SQUARINGS,
    TEMPORAL_TAU,
    UPSAMPLE_TAU,
)
from .uniforms import (
    BandConstants,
    CombineConstants,
    CompositeConstants,
    FilterConstants,
    TemporalConstants,
    VoxelConstants,
)


def band_constants(
    settings: SSOSettings,
    band: str,
    diagonal: float,
    focal_px: float,
    height_px: int,
    mean_albedo: np.ndarray | None = None,
    frame: int = 0,
) -> BandConstants:
    """The one function from settings to one band's GPU constants.

    Parameters
    ----------
    settings : validated settings.
    band : "low", "mid" or "high".
    diagonal : scene bounding-box diagonal, world units (ignored where ``dmax_abs`` is set).
    focal_px : pixels per world unit at depth 1, i.e. ``projection[1, 1] * height_px / 2``.
    height_px : image height in pixels.
    mean_albedo : (3,) linear mean diffuse colour of the scene, for ``normalize_bleeding``.
    frame : frame index of temporal accumulation (0 after every reset, and always without it):
        the sample pattern advances with it (:func:`frame_angle`, :func:`pattern_key`).
    """
    b = settings.band(band)
    d_max = b.reach(diagonal)
    scale = np.ones(4, np.float32)
    if settings.normalize_bleeding and mean_albedo is not None:
        # Floor at 0.02: a scene of near-black materials must not turn its occluders into lamps.
        scale[:3] = 1.0 / np.maximum(np.asarray(mean_albedo, np.float64), MIN_MEAN_ALBEDO)
    return BandConstants(
        focal_px=float(focal_px),
        radius_scale=float(b.radius),
        min_radius_px=float(b.min_radius_px),
        max_radius_px=max(float(b.min_radius_px), float(b.max_radius) * height_px),
        d_max=d_max,
        cos_limit=math.cos(math.radians(b.angle)),
        bias=float(settings.bias) * d_max,
        bleeding=float(settings.bleeding),
        albedo_scale=scale,
        kernel=sample_kernel(int(b.samples), settings.seed, band),
        rotation=rotation_tile(settings.seed, band, frame=frame),
        transfer=settings.transfer,
        estimator=settings.estimator,
        pattern=settings.pattern,
        pattern_key=pattern_key(settings.seed, band, frame),
        inv_thickness=1.0 / (settings.thickness * d_max) if settings.thickness > 0 else 0.0,
        # Per band pixel, which spans `resolution` G-buffer pixels.
        log_depth_ratio=math.log(SURFACE_DEPTH_RATIO) * int(b.resolution),
        thick=settings.thickness > 0,
        slices=int(b.slices),
        steps=int(b.steps),
        falloff=settings.falloff,
    )


def combine_constants(settings: SSOSettings, focal_px: float = 1.0) -> CombineConstants:
    """Constants of the combination pass; ``focal_px`` as for :func:`band_constants`, full size."""
    w = [settings.band(b).weight if settings.band(b).enabled else 0.0 for b in BANDS]
    # A disabled band is a full-size texture of ones (renderer), so it needs no upsampling.
    k = [float(settings.band(b).resolution) if settings.band(b).enabled else 1.0 for b in BANDS]
    return CombineConstants(
        weights=np.array([*w, 0.0], np.float32),
        scales=np.array([*k, 1.0], np.float32),
        focal_px=float(focal_px),
        tau=UPSAMPLE_TAU,
        mode=settings.combine,
    )


def filter_constants(settings: SSOSettings, band: str, focal_px: float) -> FilterConstants:
    """Constants of one band's filter; ``focal_px`` at the band's size (full-size focal / k)."""
    radius = int(settings.band(band).filter_radius)
    return FilterConstants(
        focal_px=float(focal_px),
        tau=FILTER_TAU,
        ridge=FILTER_RIDGE,
        radius=radius,
        normal_squarings=FILTER_NORMAL_SQUARINGS,
        tile=ROTATION_TILE,
    )


def temporal_constants(
    settings: SSOSettings,
    size: tuple[int, int],
    k: int,
    focal_px: float,
    previous_projection: np.ndarray,
    rotation: np.ndarray,
    reproject: np.ndarray | None = None,
    projection: np.ndarray | None = None,
) -> TemporalConstants:
    """Constants of one band's temporal accumulation at 1/``k`` of the image ``size`` (W, H).

    ``focal_px`` is the full-size one (the band's is focal_px / k); ``previous_projection`` the
    (4, 4) projection of the frame the history was made in; ``rotation`` the (3, 3) rotation
    from the current camera space to the previous one. With ``reproject`` (4, 4: the current
    camera space to the previous clip space) and this frame's ``projection``, the pass takes
    the motion from the camera alone (``camera_motion``: a still scene, no motion target).
    """
    w, h = size
    p = np.asarray(previous_projection, np.float64)
    rows = np.zeros((3, 4), np.float32)
    rows[:, :3] = np.asarray(rotation, np.float64)
    camera = reproject is not None and projection is not None
    return TemporalConstants(
        rotation=rows,
        reproject=np.asarray(reproject if camera else np.eye(4), np.float32),
        project=np.asarray(projection if camera else np.eye(4), np.float32),
        camera_motion=camera,
        ndc_scale=np.array([2.0 * k / w, 2.0 * k / h], np.float32),
        unproject=np.array([1.0 / p[0, 0], 1.0 / p[1, 1]], np.float32),
        focal_px=float(focal_px) / k,
        tau=TEMPORAL_TAU,
        coverage=TEMPORAL_COVERAGE,
        frames=int(settings.temporal_frames),
        normal_squarings=TEMPORAL_NORMAL_SQUARINGS,
        clamp_radius=TEMPORAL_CLAMP_RADIUS,
    )


def composite_constants(settings: SSOSettings) -> CompositeConstants:
    d = np.asarray(settings.light_dir, np.float64)
    d = d / np.linalg.norm(d)
    amb = np.asarray(settings.ambient_color, np.float32) * settings.ambient
    return CompositeConstants(
        ambient=np.array([*amb, 0.0], np.float32),
        direct=np.array([settings.direct] * 3 + [0.0], np.float32),
        light_dir=np.array([*d, 0.0], np.float32),
        background=np.array([*settings.background, 1.0], np.float32),
    )


def enum_defines(*enums: type[enum.IntEnum]) -> dict[str, int]:
    """``SSO_TRANSFER_SQRT = 0`` style defines for every member, so GLSL compares by name."""
    out = {}
    for e in enums:
        for m in e:
            out[f"SSO_{e.__name__.upper()}_{m.name}"] = int(m)
    return out


def pattern_defines(c: BandConstants) -> dict[str, object]:
    """The sample pattern's switch and the hash constants (uint literals) for pattern.glsl."""
    ign_x, ign_y, ign_whole, ign_fraction = ign_fixed_point()
    return {
        **enum_defines(Pattern),
        "SSO_PATTERN": int(c.pattern),
        "SSO_TILE": c.tile,
        "SSO_PCG_MULTIPLIER": f"{PCG_MULTIPLIER}u",
        "SSO_PCG_INCREMENT": f"{PCG_INCREMENT}u",
        "SSO_IGN_X": f"{ign_x}u",
        "SSO_IGN_Y": f"{ign_y}u",
        "SSO_IGN_WHOLE": f"{ign_whole}u",
        "SSO_IGN_FRACTION": f"{ign_fraction}u",
    }


def band_defines(c: BandConstants) -> dict[str, object]:
    """Defines of ``obscurance.frag`` (estimators paper and hemisphere)."""
    return {
        **enum_defines(Transfer, Estimator),
        **pattern_defines(c),
        "SSO_SAMPLES": c.samples,
        "SSO_TRANSFER": int(c.transfer),
        "SSO_ESTIMATOR": int(c.estimator),
    }


def horizon_defines(c: BandConstants) -> dict[str, object]:
    """Defines of ``horizon.frag``."""
    return {
        **enum_defines(Transfer),
        **pattern_defines(c),
        "SSO_SLICES": c.slices,
        "SSO_STEPS": c.steps,
        "SSO_THICK": int(c.thick),
        "SSO_TRANSFER": int(c.transfer),
    }


def filter_defines(c: FilterConstants, axis: int) -> dict[str, int]:
    """``axis`` 0 filters along x, 1 along y (the filter is separable: two draws)."""
    return {
        "SSO_FILTER_RADIUS": c.radius,
        "SSO_FILTER_NORMAL_SQUARINGS": c.normal_squarings,
        "SSO_FILTER_AXIS": int(axis),
        "SSO_FILTER_PLATEAU": c.plateau,
    }


def temporal_defines(c: TemporalConstants) -> dict[str, int]:
    return {
        "SSO_TEMPORAL_FRAMES": c.frames,
        "SSO_TEMPORAL_NORMAL_SQUARINGS": c.normal_squarings,
        "SSO_TEMPORAL_CLAMP_RADIUS": c.clamp_radius,
        "SSO_CAMERA_MOTION": int(c.camera_motion),
    }


def combine_defines(c: CombineConstants) -> dict[str, int]:
    return {
        **enum_defines(Combine),
        "SSO_COMBINE": int(c.mode),
    }


# --------------------------------------------------------------------------------------------
# The low band's voxel grid (--low-source voxels; docs/algorithm.md, section 3.3)
# --------------------------------------------------------------------------------------------


def voxel_grid(bounds: np.ndarray, resolution: int) -> tuple[np.ndarray, float, np.ndarray]:
    """The grid over a scene's (2, 3) ``bounds``: (origin (3,) float64, cell size, dims (3,)).

    Cubic cells, ``resolution`` of them along the box's longest side, which they overhang by
    half a cell at each end (every side at least that), so the box's faces (a floor, the walls
    of a room) lie inside cells, not on the grid's boundary.
    """
    lo, hi = (np.asarray(b, np.float64) for b in bounds)
    extent = np.maximum(hi - lo, 0.0)
    n = int(resolution)
    cell = float(extent.max()) / (n - 1)
    dims = np.minimum(np.ceil(extent / cell - 1e-9).astype(np.int64) + 1, n)
    origin = (lo + hi) / 2.0 - dims * cell / 2.0
    return origin, cell, dims


def voxel_constants(
    settings: SSOSettings, bounds: np.ndarray, view: np.ndarray, d_max: float
) -> VoxelConstants:
    """The grid of ``settings.voxel_resolution`` over ``bounds`` (this frame's scene) and the
    low band's ray march for a camera of ``view`` (4, 4) and reach ``d_max`` (world units): its
    far field from ``settings.voxel_near`` × d_max on."""
    origin, cell, dims = voxel_grid(bounds, settings.voxel_resolution)
    to_world = np.linalg.inv(np.asarray(view, np.float64))[:3].astype(np.float32)
    # A ray crosses at most |dx| + |dy| + |dz| <= sqrt(3) * length cells, plus the first one.
    reach = d_max / cell
    steps = int(min(math.ceil(math.sqrt(3.0) * reach) + 2, int(dims.sum()) + 2))
    return VoxelConstants(
        to_world=to_world,
        origin=np.array([*origin, 0.0], np.float32),
        dims=np.array([*dims, 0], np.float32),
        cell_size=float(cell),
        start=math.sqrt(3.0),
        far_start=float(settings.voxel_near) * reach,
        steps=steps,
    )


def near_constants(settings: SSOSettings, low: BandConstants) -> BandConstants:
    """The low band's near field (``--voxel-near`` > 0): the screen estimator's low band
    ``low`` with its screen reach cut to ``voxel_near`` × d_max and ρ still of d / d_max, so
    that a hit within the near range weighs what it weighs in the whole band."""
    return dataclasses.replace(low, radius_scale=low.radius_scale * float(settings.voxel_near))


def low_source(settings: SSOSettings, geometry: bool) -> LowSource:
    """The source that draws the low band: ``settings.low_source``, with ``auto`` resolved to
    voxels where the renderer has the scene's ``geometry`` and to screen where it has a
    G-buffer alone."""
    if settings.low_source == LowSource.AUTO:
        return LowSource.VOXELS if geometry else LowSource.SCREEN
    return settings.low_source


def voxel_defines(c: BandConstants, v: VoxelConstants) -> dict[str, object]:
    """Defines of ``voxel_obscurance.frag``."""
    return {
        **enum_defines(Transfer),
        **pattern_defines(c),
        "SSO_SAMPLES": c.samples,
        "SSO_TRANSFER": int(c.transfer),
        "SSO_VOXEL_STEPS": int(v.steps),
        "SSO_VOXEL_NEAR": int(v.far_start > 0.0),
    }
