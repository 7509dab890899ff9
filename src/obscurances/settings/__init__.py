"""Settings in physical units, and the packed GPU constants derived from them.

Two types joined by pure functions (the split XeGTAO makes between ``GTAOSettings`` and
``GTAOConstants``):

* :class:`SSOSettings` / :class:`BandSettings` are frozen dataclasses in the units a user thinks
  in (degrees, fractions of the scene's bounding-box diagonal, pixels). Each field is declared
  once with :func:`setting`, a :class:`SettingSpec` (kind, range, unit, help, the estimators it
  applies to, its panel widget); the CLI flags and their ``--help`` text, the TOML keys, the
  validation and the panels read it (:func:`specs`), and :func:`knobs` lists a band's knobs for
  the estimator drawing it.
* :class:`BandConstants`, :class:`FilterConstants`, :class:`TemporalConstants`,
  :class:`CombineConstants`, :class:`CompositeConstants` are what the shaders read from a std140
  uniform block. The GLSL declaration of each block is generated from the same field list
  (:meth:`UniformBlock.glsl`), and the NumPy twins read the very same objects, so no number
  lives in both Python and GLSL.

Switches and counts (transfer function, estimator, combination mode, sample pattern, sample
count, filter radius, history length, motion vectors on or off) are GLSL ``#define`` s,
produced by :func:`band_defines` and friends from the enums and constants below.

The package, by concern (each module imports only those above it):

* :mod:`.fields` - The settings' vocabulary.
* :mod:`.tuned` - Tuned constants of the passes, each with its reason and source.
* :mod:`.patterns` - The sample patterns' mathematics.
* :mod:`.bands` - The bands' settings, the default bands and the paper's.
* :mod:`.options` - The user's settings.
* :mod:`.uniforms` - GPU constants.
* :mod:`.constants` - Pure functions from settings to GPU constants and shader #defines.
* :mod:`.peers` - The peer estimators' own constants and their GPU block.
"""

from __future__ import annotations

from .bands import (
    DEFAULT_HIGH,
    DEFAULT_LOW,
    DEFAULT_MID,
    FILTER_MAX_RADIUS,
    PAPER_BANDS,
    BandSettings,
)
from .constants import (
    band_constants,
    band_defines,
    combine_constants,
    combine_defines,
    composite_constants,
    enum_defines,
    filter_constants,
    filter_defines,
    horizon_defines,
    low_source,
    near_constants,
    pattern_defines,
    temporal_constants,
    temporal_defines,
    voxel_constants,
    voxel_defines,
    voxel_grid,
)
from .fields import (
    BANDS,
    Combine,
    Estimator,
    Falloff,
    Kind,
    LowSource,
    Method,
    Pattern,
    SettingSpec,
    Transfer,
    Widget,
    check_settings,
    flag_name,
    setting,
    setting_key,
    specs,
)
from .options import PRESETS, SSOSettings, band_method, knobs
from .patterns import (
    GOLDEN_FRACTION,
    IGN_SCALE,
    IGN_X,
    IGN_Y,
    PCG_INCREMENT,
    PCG_MULTIPLIER,
    ROTATION_TILE,
    filter_plateau,
    frame_angle,
    ign_fixed_point,
    pattern_key,
    pcg2d,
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
    UniformBlock,
    VoxelConstants,
)

__all__ = [
    "BANDS",
    "DEFAULT_HIGH",
    "DEFAULT_LOW",
    "DEFAULT_MID",
    "FILTER_MAX_RADIUS",
    "FILTER_NORMAL_SQUARINGS",
    "FILTER_RIDGE",
    "FILTER_TAU",
    "GOLDEN_FRACTION",
    "IGN_SCALE",
    "IGN_X",
    "IGN_Y",
    "MIN_MEAN_ALBEDO",
    "PAPER_BANDS",
    "PCG_INCREMENT",
    "PCG_MULTIPLIER",
    "PRESETS",
    "ROTATION_TILE",
    "SURFACE_DEPTH_RATIO",
    "TEMPORAL_CLAMP_RADIUS",
    "TEMPORAL_COVERAGE",
    "TEMPORAL_NORMAL_SQUARINGS",
    "TEMPORAL_TAU",
    "UPSAMPLE_TAU",
    "BandConstants",
    "BandSettings",
    "Combine",
    "CombineConstants",
    "CompositeConstants",
    "Estimator",
    "Falloff",
    "FilterConstants",
    "Kind",
    "LowSource",
    "Method",
    "Pattern",
    "SSOSettings",
    "SettingSpec",
    "TemporalConstants",
    "Transfer",
    "UniformBlock",
    "VoxelConstants",
    "Widget",
    "band_constants",
    "band_defines",
    "band_method",
    "check_settings",
    "combine_constants",
    "combine_defines",
    "composite_constants",
    "enum_defines",
    "filter_constants",
    "filter_defines",
    "filter_plateau",
    "flag_name",
    "frame_angle",
    "horizon_defines",
    "ign_fixed_point",
    "knobs",
    "low_source",
    "near_constants",
    "pattern_defines",
    "pattern_key",
    "pcg2d",
    "rotation_tile",
    "sample_kernel",
    "setting",
    "setting_key",
    "specs",
    "temporal_constants",
    "temporal_defines",
    "voxel_constants",
    "voxel_defines",
    "voxel_grid",
]
