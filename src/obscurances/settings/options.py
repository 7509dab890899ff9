"""The user's settings: :class:`BandSettings`, :class:`SSOSettings`, their defaults and the named
presets.
"""

from __future__ import annotations

import dataclasses
import enum
import json
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..errors import SettingsError
from .fields import (
    BANDS,
    Combine,
    Estimator,
    LowSource,
    Pattern,
    Transfer,
    _check_ranges,
    _choice,
    _knob,
    setting_key,
)

# Largest filter half-width (band pixels): 2 x 16 + 1 taps per axis is already far beyond what
# any band needs (the low band at 1/4 size and radius 16 spans 132 full-size pixels).
FILTER_MAX_RADIUS = 16


@dataclass(frozen=True)
class BandSettings:
    """One frequency band of the obscurance map (the paper, section 3 and Figure 3).

    A band is the paper's algorithm run with its own acceptance cone, reach and screen footprint.
    ``dmax`` is relative to the scene's bounding-box diagonal so that any model renders sensibly
    untouched; ``dmax_abs`` overrides it in world units.
    """

    enabled: bool = field(
        default=True, metadata={"help": "compute this band (off: it counts as fully open)"}
    )
    angle: float = _knob(
        60.0,
        "limit angle between S - P and P's normal: samples inside it count",
        "degrees",
        0.0,
        90.0,
        lo_open=True,
    )
    dmax: float = _knob(
        0.05,
        "reach d_max as a fraction of the scene's bounding-box diagonal",
        "x diagonal",
        0.0,
        10.0,
        lo_open=True,
    )
    dmax_abs: float | None = _knob(
        None, "reach d_max in world units (overrides dmax)", "world units", 0.0, None, lo_open=True
    )
    radius: float = _knob(
        1.0,
        "screen sampling radius as a multiple of d_max projected at the pixel's depth",
        "x projected d_max",
        0.0,
        8.0,
        lo_open=True,
    )
    min_radius_px: float = _knob(2.0, "smallest screen sampling radius", "pixels", 1.0, 4096.0)
    max_radius: float = _knob(
        0.25,
        "largest screen sampling radius as a fraction of image height",
        "x height",
        0.0,
        4.0,
        lo_open=True,
    )
    samples: int = _knob(
        12, "samples per pixel (estimators paper and hemisphere)", "samples", 1, 256
    )
    slices: int = _knob(
        2,
        "screen-space slices per pixel, each a plane through the view vector (estimator horizon)",
        "slices",
        1,
        16,
    )
    steps: int = _knob(4, "samples per side of each slice (estimator horizon)", "steps", 1, 64)
    resolution: int = _knob(
        1,
        "compute the band at 1/N of the image size in each direction, then upsample it "
        "depth- and normal-aware (low frequencies need fewer pixels)",
        "divisor",
        1,
        8,
    )
    filter_radius: int = _knob(
        0,
        "half-width of the band's depth- and normal-aware smoothing filter, in the band's own "
        "pixels (0: off; 2 or more cancels the 4x4 rotation tile's pattern on a plane)",
        "band pixels",
        0,
        FILTER_MAX_RADIUS,
    )
    weight: float = _knob(1.0, "weight of this band in the 'mean' combination", "", 0.0, 100.0)

    def validate(self, band: str) -> BandSettings:
        for name in _INTEGER_FIELDS:
            value = getattr(self, name)
            if not isinstance(value, (int, np.integer)) or isinstance(value, bool):
                raise SettingsError(
                    "{setting} must be an integer", "give a whole number", setting_key(band, name)
                )
        _check_ranges(self, band)
        return self

    def reach(self, diagonal: float) -> float:
        """d_max in world units for a scene of the given bounding-box diagonal."""
        return float(self.dmax_abs) if self.dmax_abs is not None else float(self.dmax) * diagonal


# Band fields that are counts (whole numbers): annotated ``int``.
_INTEGER_FIELDS = tuple(f.name for f in dataclasses.fields(BandSettings) if f.type == "int")


# Default bands. The paper gives no numbers; the reaches follow its description of what each band
# is for (section 1): high = relief and corners (short reach), mid = the larger parts of an
# object, low = objects on each other (long reach).
# The defaults are the horizon estimator's, chosen by docs/quality.md ("Estimators against both
# references"): no limit cone (90 degrees: the estimand is W(P) over the whole hemisphere), the
# slices and steps that the report measured within the frame cost (the f9b8da4 default's x 1.5:
# the high band, at full size, takes one slice of 3 steps a side and its filter at radius 1, the
# mid band one slice of 6; the low band, at 1/16 of the pixels, affords 2 of 8), each band at
# the resolution its
# frequency needs (XeGTAO, Filament and HBAO run AO at half resolution; MSSAO computes coarse
# scales on coarse buffers), upsampled depth- and normal-aware, and filtered where its noise
# shows (the filter cancels a per-pixel pattern from radius 2 on, settings.filter_plateau).
DEFAULT_LOW = BandSettings(
    angle=90.0,
    dmax=0.25,
    radius=1.0,
    max_radius=0.4,
    samples=12,
    slices=2,
    steps=8,
    resolution=4,
    filter_radius=3,
)
DEFAULT_MID = BandSettings(
    angle=90.0,
    dmax=0.08,
    radius=1.0,
    max_radius=0.2,
    samples=8,
    slices=1,
    steps=6,
    resolution=2,
    filter_radius=2,
)
DEFAULT_HIGH = BandSettings(
    angle=90.0,
    dmax=0.02,
    radius=1.0,
    max_radius=0.1,
    samples=12,
    slices=1,
    steps=3,
    resolution=1,
    filter_radius=1,
)

# The paper's whole method (``SSOSettings.preset("paper")``, ``--preset paper``): its estimator,
# every band at full size, no filter, random numbers from a texture (the 4x4 tile), no temporal
# accumulation; limit angles, reaches and sample counts as docs/quality.md chose them for it
# (a joint grid over the three bands' angles put low 40, mid 70, high 65 degrees lowest on the
# combined map; mid at 8 samples: 12 bought nothing there).
PAPER_BANDS = {
    "low": BandSettings(angle=40.0, dmax=0.25, max_radius=0.4, samples=12),
    "mid": BandSettings(angle=70.0, dmax=0.08, max_radius=0.2, samples=8),
    "high": BandSettings(angle=65.0, dmax=0.02, max_radius=0.1, samples=12),
}


@dataclass(frozen=True)
class SSOSettings:
    """Every setting of the renderer, in physical units, with defaults.

    Build one with keyword arguments (``SSOSettings(transfer="linear")``) or change one with
    :meth:`replace`. :meth:`validate` raises :class:`~obscurances.errors.SettingsError` naming the
    flag of the first setting out of range.
    """

    low: BandSettings = DEFAULT_LOW
    mid: BandSettings = DEFAULT_MID
    high: BandSettings = DEFAULT_HIGH
    transfer: Transfer = field(
        default=Transfer.SQRT,
        metadata={
            "help": "transfer function rho(d): sqrt (paper), linear, exp, ao",
            "choices": Transfer,
        },
    )
    estimator: Estimator = field(
        default=Estimator.HORIZON,
        metadata={
            "help": "paper: mean over accepted samples; hemisphere: every sample counts, "
            "open ones as 1; horizon: slices of the depth buffer with sector bitmasks, "
            "consistent with the height-field reference",
            "choices": Estimator,
        },
    )
    thickness: float = _knob(
        0.0,
        "assumed thickness of what the depth buffer shows, behind each visible point "
        "(estimator horizon; 0: thin shells, as the height-field reference assumes; large: "
        "solid, as horizon-based AO assumes)",
        "x d_max",
        0.0,
        1000.0,
    )
    combine: Combine = field(
        default=Combine.PRODUCT,
        metadata={
            "help": "band combination: product, min, mean (weighted by --BAND-weight)",
            "choices": Combine,
        },
    )
    pattern: Pattern = field(
        default=Pattern.IGN,
        metadata={
            "help": "per-pixel sample pattern: tile (a repeated 4x4 table of rotations, as the "
            "paper's random-number texture), hash (PCG2D hash of pixel, seed and band: rotation "
            "and radius offset, no period), ign (interleaved gradient noise, Jimenez 2014)",
            "choices": Pattern,
        },
    )
    # 0.5: the final image's error against a one-bounce reference (docs/quality.md, "Colour
    # bleeding", benchmarks/bleeding_choice.py) is lowest there, normalised.
    bleeding: float = _knob(
        0.5,
        "colour bleeding strength: 0 gives grey obscurance, 1 the occluder's full diffuse colour",
        "",
        0.0,
        1.0,
    )
    normalize_bleeding: bool = field(
        default=True,
        metadata={
            "help": "divide each occluder's colour by the scene's mean albedo (the average "
            "reflectivity of Iones et al. 2003), so that a grey scene gives plain obscurance "
            "and dark scenes are not darkened twice; off: the occluder's raw colour"
        },
    )
    bias: float = _knob(
        0.002,
        "a sample must rise above P's tangent plane by this fraction of "
        "d_max (keeps flat surfaces from occluding themselves)",
        "x d_max",
        0.0,
        0.5,
    )
    ambient: float = _knob(0.85, "ambient light intensity", "", 0.0, 16.0)
    ambient_color: tuple[float, float, float] = field(
        default=(1.0, 1.0, 1.0), metadata={"help": "ambient light colour, linear RGB", "vector": 3}
    )
    direct: float = _knob(
        0.35, "direct (directional, unshadowed) light intensity; 0 turns it off", "", 0.0, 16.0
    )
    light_dir: tuple[float, float, float] = field(
        default=(-0.4, 0.75, 0.55),
        metadata={
            "help": "direction toward the direct light in camera space (x right, y up, z back)",
            "vector": 3,
        },
    )
    background: tuple[float, float, float] = field(
        default=(0.02, 0.022, 0.03),
        metadata={"help": "background colour of the final image, linear RGB", "vector": 3},
    )
    smooth_normals: bool = field(
        default=False,
        metadata={
            "help": "use smooth vertex normals instead of flat per-face normals "
            "(shows why the paper uses flat ones)"
        },
    )
    cull_back_faces: bool = field(
        default=False,
        metadata={
            "help": "skip triangles that face away from the camera in the G-buffer (a closed "
            "model's back half: less rasterisation); off by default, since single-sided open "
            "geometry (banners, leaves, a lone wall) vanishes seen from behind"
        },
    )
    seed: int = field(default=0, metadata={"help": "seed of the sample pattern"})
    temporal: bool = field(
        default=False,
        metadata={
            "help": "temporal accumulation: blend each band with its history reprojected from "
            "the previous frame (motion vectors), rejected where the surface is not the same "
            "(disocclusion); the sample pattern turns every frame, so a still view converges "
            "to many more samples; any change of settings, scene or size starts afresh. Off "
            "for a single frame; on by default for sequences (view, animate, render --frames "
            "N > 1) unless --no-temporal"
        },
    )
    temporal_frames: int = _knob(
        16,
        "history length cap of temporal accumulation: the newest frame weighs at least 1/N "
        "(longer: smoother, slower to follow change)",
        "frames",
        1,
        256,
    )
    low_source: LowSource = field(
        default=LowSource.SCREEN,
        metadata={
            "help": "where the low band finds its occluders: screen (the depth buffer, one "
            "layer) or voxels (a voxel grid of the whole scene made every frame and traced "
            "with --low-samples cosine-weighted rays per pixel: occluders off screen and "
            "behind the first surface count)",
            "choices": LowSource,
        },
    )
    voxel_resolution: int = _knob(
        128,
        "cells along the longest side of the scene's voxel grid (--low-source voxels); "
        "GPU memory 4 bytes a cell",
        "cells",
        8,
        512,
    )

    def __post_init__(self) -> None:
        object.__setattr__(self, "transfer", _choice(Transfer, self.transfer))
        object.__setattr__(self, "estimator", _choice(Estimator, self.estimator))
        object.__setattr__(self, "combine", _choice(Combine, self.combine))
        object.__setattr__(self, "pattern", _choice(Pattern, self.pattern))
        object.__setattr__(self, "low_source", _choice(LowSource, self.low_source))
        for name in ("ambient_color", "light_dir", "background"):
            object.__setattr__(self, name, tuple(float(v) for v in getattr(self, name)))

    def band(self, name: str) -> BandSettings:
        return getattr(self, name)

    @classmethod
    def preset(cls, name: str) -> SSOSettings:
        """A named set of settings (:data:`PRESETS`): ``"default"``, or ``"paper"``, the method
        of Sunyer et al. 2010 as it stands (estimator, bands at full size, no filter, the 4x4
        random-number tile, no temporal accumulation)."""
        try:
            return PRESETS[str(name).lower()]()
        except KeyError:
            raise SettingsError(
                f"unknown preset '{name}'", f"use one of {', '.join(PRESETS)}"
            ) from None

    def replace(self, **changes: Any) -> SSOSettings:
        return dataclasses.replace(self, **changes)

    def replace_band(self, name: str, **changes: Any) -> SSOSettings:
        return dataclasses.replace(self, **{name: dataclasses.replace(self.band(name), **changes)})

    def validate(self) -> SSOSettings:
        for name in BANDS:
            self.band(name).validate(name)
        n = self.temporal_frames
        if not isinstance(n, (int, np.integer)) or isinstance(n, bool):
            raise SettingsError(
                "{setting} must be an integer", "give a whole number", "temporal_frames"
            )
        v = self.voxel_resolution
        if not isinstance(v, (int, np.integer)) or isinstance(v, bool):
            raise SettingsError(
                "{setting} must be an integer", "give a whole number", "voxel_resolution"
            )
        s = self.seed  # the patterns use 32 bits of it: a larger seed would wrap silently
        if not isinstance(s, (int, np.integer)) or isinstance(s, bool) or not 0 <= s < 2**32:
            raise SettingsError(
                f"{{setting}} {s!r:.40} is not a whole number in [0, 2^32)",
                "give e.g. {setting} 7",
                "seed",
            )
        _check_ranges(self, "")
        for name in ("ambient_color", "background"):
            c = np.asarray(getattr(self, name))
            if c.shape != (3,) or not np.isfinite(c).all() or (c < 0).any():
                raise SettingsError(
                    "{setting} must be three finite values >= 0", "give it as R,G,B", name
                )
        d = np.asarray(self.light_dir)
        if d.shape != (3,) or not np.isfinite(d).all() or not np.linalg.norm(d) > 0:
            raise SettingsError(
                "{setting} must be a non-zero finite 3-vector", "give it as X,Y,Z", "light_dir"
            )
        if not any(self.band(b).enabled for b in BANDS):
            raise SettingsError("every band is disabled", "enable at least one of low, mid, high")
        return self

    def resolved(self, diagonal: float) -> SSOSettings:
        """These settings with each band's reach fixed in world units (``dmax_abs`` set)."""
        return dataclasses.replace(
            self,
            **{
                b: dataclasses.replace(self.band(b), dmax_abs=self.band(b).reach(diagonal))
                for b in BANDS
            },
        )

    def to_dict(self) -> dict[str, Any]:
        out: dict[str, Any] = {}
        for f in dataclasses.fields(self):
            v = getattr(self, f.name)
            if isinstance(v, BandSettings):
                out[f.name] = dataclasses.asdict(v)
            elif isinstance(v, enum.IntEnum):
                out[f.name] = v.name.lower()
            elif isinstance(v, tuple):
                out[f.name] = list(v)
            else:
                out[f.name] = v
        return out

    def to_json(self) -> str:
        return json.dumps(self.to_dict(), sort_keys=True)

    @classmethod
    def from_dict(cls, data: dict[str, Any], base: SSOSettings | None = None) -> SSOSettings:
        """Inverse of :meth:`to_dict`, on top of ``base`` (default: the defaults); a key
        ``preset`` starts from that preset instead (:meth:`preset`). Unknown keys raise
        :class:`SettingsError`."""
        data = dict(data)
        if "preset" in data:
            base = cls.preset(data.pop("preset"))
        base = base or cls()
        known = {f.name for f in dataclasses.fields(cls)}
        band_known = {f.name for f in dataclasses.fields(BandSettings)}
        kwargs: dict[str, Any] = {}
        for key, value in data.items():
            if key not in known:
                raise SettingsError(
                    f"unknown setting '{key}'",
                    f"use one of {', '.join(sorted(known | {'preset'}))}",
                )
            if key in BANDS:
                bad = set(value) - band_known
                if bad:
                    raise SettingsError(
                        f"unknown band setting '{key}.{sorted(bad)[0]}'",
                        f"use one of {', '.join(sorted(band_known))}",
                    )
                kwargs[key] = dataclasses.replace(base.band(key), **value)
            else:
                kwargs[key] = tuple(value) if isinstance(value, list) else value
        return dataclasses.replace(base, **kwargs)


def _paper() -> SSOSettings:
    return SSOSettings(
        estimator=Estimator.PAPER,
        pattern=Pattern.TILE,
        temporal=False,
        bleeding=1.0,
        **PAPER_BANDS,
    )


#: Named settings: what ``--preset NAME`` starts from (flags and files change it from there).
PRESETS: dict[str, Any] = {"default": SSOSettings, "paper": _paper}


def _default_band(name: str) -> BandSettings:
    return {"low": DEFAULT_LOW, "mid": DEFAULT_MID, "high": DEFAULT_HIGH}[name]
