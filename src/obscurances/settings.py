"""Settings in physical units, and the packed GPU constants derived from them.

Two types joined by pure functions (the split XeGTAO makes between ``GTAOSettings`` and
``GTAOConstants``):

* :class:`SSOSettings` / :class:`BandSettings` are frozen dataclasses in the units a user thinks
  in (degrees, fractions of the scene's bounding-box diagonal, pixels). Each field carries its
  documented range in ``metadata``; the CLI flags, their ``--help`` text and the validation are all
  generated from it.
* :class:`BandConstants`, :class:`FilterConstants`, :class:`TemporalConstants`,
  :class:`CombineConstants`, :class:`CompositeConstants` are what the shaders read from a std140
  uniform block. The GLSL declaration of each block is generated from the same field list
  (:meth:`UniformBlock.glsl`), and the NumPy reference reads the very same objects, so no number
  lives in both Python and GLSL.

Switches and counts (transfer function, estimator, combination mode, sample pattern, sample
count, filter radius, history length, motion vectors on or off) are GLSL ``#define`` s,
produced by :func:`band_defines` and friends from the enums and constants below.
"""

from __future__ import annotations

import dataclasses
import enum
import json
import math
from dataclasses import dataclass, field
from typing import Any, ClassVar

import numpy as np

from .errors import SettingsError

BANDS: tuple[str, ...] = ("low", "mid", "high")


class Transfer(enum.IntEnum):
    """Obscurance transfer function ρ(x), x = d / d_max in [0, 1); ρ = 1 beyond d_max.

    Forms follow the Girona group's reference implementation of obscurances (starviewer,
    ``ObscuranceThread::obscurance``), the lab of the paper's last author.
    """

    SQRT = 0  #: ρ = √x, the paper's choice ("√dist/d_max", read as √(d/d_max)).
    LINEAR = 1  #: ρ = x.
    EXP = 2  #: ρ = (1 − e^(−x)) / (1 − e^(−1)), normalised so that ρ(d_max) = 1.
    AO = 3  #: ρ = 0: binary ambient occlusion inside d_max.


class Estimator(enum.IntEnum):
    """How accepted samples become one value per pixel (docs/algorithm.md, "Estimators")."""

    PAPER = 0  #: Σρ / accepted count: the paper's "sum / count"; 1 when nothing is accepted.
    HEMISPHERE = 1  #: (Σρ + open) / all samples: every sample counts, open ones as ρ = 1.
    #: Slices of the height field with sector bitmasks (``horizon.frag``): converges to W(P) over
    #: the depth buffer as slices and steps grow.
    HORIZON = 2


class Combine(enum.IntEnum):
    """How the three band maps become one obscurance map."""

    PRODUCT = 0  #: O = O_low · O_mid · O_high: every band darkens; keeps each band's detail.
    MIN = 1  #: O = min(O_low, O_mid, O_high): the strongest band wins; no double counting.
    MEAN = 2  #: O = Σ w_b O_b / Σ w_b with each band's ``weight``.


class Pattern(enum.IntEnum):
    """Where each pixel's rotation of the sample kernel (and the offset of its radii) comes from
    (docs/algorithm.md, "Sample patterns"; ``shaders/pattern.glsl``, ``reference.pattern``)."""

    TILE = 0  #: a 4×4 table of stratified rotations, repeated: the paper's random-number texture.
    HASH = 1  #: PCG2D integer hash of (pixel, seed, band): rotation and radial offset, no period.
    IGN = 2  #: interleaved gradient noise (Jimenez 2014): neighbouring pixels spread evenly.


class LowSource(enum.IntEnum):
    """Where the low band finds its occluders (docs/algorithm.md, section 3.3)."""

    SCREEN = 0  #: the depth buffer, as the other bands: one layer, nothing off screen.
    #: A voxel grid of the whole scene made every frame (``voxelize.*``), traced per pixel
    #: (``voxel_obscurance.frag``): sees behind the camera, above the frame and behind the first
    #: visible surface.
    VOXELS = 1


def _choice(enum_cls: type[enum.IntEnum], value: Any) -> enum.IntEnum:
    if isinstance(value, enum_cls):
        return value
    try:
        return enum_cls[str(value).upper()]
    except KeyError:
        names = ", ".join(m.name.lower() for m in enum_cls)
        raise SettingsError(
            f"unknown {enum_cls.__name__.lower()} '{value}'", f"use one of {names}"
        ) from None


def _knob(
    default: Any,
    help: str,
    unit: str = "",
    lo: float | None = None,
    hi: float | None = None,
    lo_open: bool = False,
    hi_open: bool = False,
) -> Any:
    """A dataclass field with its documented range (used by validation, CLI and viewer)."""
    meta = {"help": help, "unit": unit, "lo": lo, "hi": hi, "lo_open": lo_open, "hi_open": hi_open}
    return field(default=default, metadata=meta)


def _range_text(meta: dict) -> str:
    lo, hi = meta["lo"], meta["hi"]
    if lo is None and hi is None:
        return ""
    left = "(" if meta["lo_open"] else "["
    right = ")" if meta["hi_open"] else "]"
    return (
        f"{left}{'-inf' if lo is None else f'{lo:g}'}, {'inf' if hi is None else f'{hi:g}'}{right}"
    )


def _check_ranges(obj: Any, prefix: str) -> None:
    for f in dataclasses.fields(obj):
        meta = f.metadata
        if "lo" not in meta:
            continue
        value = getattr(obj, f.name)
        if value is None or isinstance(value, bool):
            continue
        lo, hi = meta["lo"], meta["hi"]
        bad = not math.isfinite(float(value))
        if lo is not None:
            bad |= value <= lo if meta["lo_open"] else value < lo
        if hi is not None:
            bad |= value >= hi if meta["hi_open"] else value > hi
        if bad:
            unit = f" {meta['unit']}" if meta["unit"] else ""
            raise SettingsError(
                f"{flag_name(prefix, f.name)} = {value:g} is outside {_range_text(meta)}{unit}",
                f"give a value in that range ({meta['help'].rstrip('.')})",
            )


def flag_name(prefix: str, name: str) -> str:
    """The CLI flag of a settings field: ``flag_name('low', 'dmax') == '--low-dmax'``."""
    stem = name.replace("_", "-")
    return f"--{prefix}-{stem}" if prefix else f"--{stem}"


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
                    f"{flag_name(band, name)} must be an integer", "give a whole number"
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
# the high band, at full size, takes one slice and its filter at radius 1; the low band, at 1/16
# of the pixels, affords 8 steps a side), each band at the resolution its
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
    slices=2,
    steps=4,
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
    steps=4,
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
        n = self.temporal_frames  # generated CLI flags parse numbers as floats: 16.0 is 16
        if isinstance(n, float) and n.is_integer():
            object.__setattr__(self, "temporal_frames", int(n))
        v = self.voxel_resolution
        if isinstance(v, float) and v.is_integer():
            object.__setattr__(self, "voxel_resolution", int(v))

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
            raise SettingsError("--temporal-frames must be an integer", "give a whole number")
        v = self.voxel_resolution
        if not isinstance(v, (int, np.integer)) or isinstance(v, bool):
            raise SettingsError("--voxel-resolution must be an integer", "give a whole number")
        s = self.seed  # the patterns use 32 bits of it: a larger seed would wrap silently
        if not isinstance(s, (int, np.integer)) or isinstance(s, bool) or not 0 <= s < 2**32:
            raise SettingsError(
                f"--seed {s!r:.40} is not a whole number in [0, 2^32)", "give e.g. --seed 7"
            )
        _check_ranges(self, "")
        for name in ("ambient_color", "background"):
            c = np.asarray(getattr(self, name))
            if c.shape != (3,) or not np.isfinite(c).all() or (c < 0).any():
                raise SettingsError(
                    f"{flag_name('', name)} must be three finite values >= 0", "give it as R,G,B"
                )
        d = np.asarray(self.light_dir)
        if d.shape != (3,) or not np.isfinite(d).all() or not np.linalg.norm(d) > 0:
            raise SettingsError(
                "--light-dir must be a non-zero finite 3-vector", "give it as X,Y,Z"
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


# Size of the tiled per-pixel rotation pattern. The paper reads its random numbers from a texture;
# a 4x4 tile is the interleaved-sampling size Crytek SSAO and HBAO use (docs/algorithm.md).
ROTATION_TILE = 4

# Lowest mean albedo that colour-bleeding normalisation divides by (see band_constants).
MIN_MEAN_ALBEDO = 0.02

# Two neighbouring depth-buffer pixels are one surface when their depths differ by at most this
# ratio: the height-field reference's silhouette rule (trace.py), which the horizon estimator
# applies per pixel of the gap between its samples.
SURFACE_DEPTH_RATIO = 1.05


def sample_kernel(samples: int, seed: int, band: str) -> np.ndarray:
    """(samples, 4) float32 rows (x, y, t, u): offsets in the unit disk, stratified in area and
    angle, t = r² and u the jitter within the ring.

    Sample i sits at radius √t_i, t_i = (i + u_i) / N (equal-area rings, so image-space neighbours
    are covered uniformly) and angle 2π(i·φ⁻¹ + v_i/N) (golden-ratio spacing). u, v come from a
    generator seeded by (seed, band), so each band has its own, reproducible pattern. The ``hash``
    and ``ign`` patterns replace u_i per pixel by fract(u_i + offset) (a Cranley-Patterson
    rotation of the jitter: every sample stays in its ring), so they need t and u.
    """
    rng = np.random.default_rng([int(seed) & 0xFFFFFFFF, BANDS.index(band), 1])
    i = np.arange(samples, dtype=np.float64)
    u, v = rng.random(samples), rng.random(samples)
    r = np.sqrt((i + u) / samples)
    golden = (math.sqrt(5.0) - 1.0) / 2.0
    a = 2.0 * math.pi * (i * golden + v / samples)
    out = np.zeros((samples, 4), np.float32)
    out[:, 0], out[:, 1] = r * np.cos(a), r * np.sin(a)
    out[:, 2], out[:, 3] = (i + u) / samples, u
    return out


def rotation_tile(seed: int, band: str, tile: int = ROTATION_TILE, frame: int = 0) -> np.ndarray:
    """(tile², 4) float32 (cos, sin) of per-pixel rotations, stratified over the full turn, all
    turned by :func:`frame_angle` at ``frame`` of temporal accumulation."""
    rng = np.random.default_rng([int(seed) & 0xFFFFFFFF, BANDS.index(band), 2])
    n = tile * tile
    angles = 2.0 * math.pi * (rng.permutation(n) + rng.random(n)) / n
    if frame:
        angles = angles + frame_angle(frame)
    out = np.zeros((n, 4), np.float32)
    out[:, 0], out[:, 1] = np.cos(angles), np.sin(angles)
    return out


# PCG2D (Jarzynski & Olano, "Hash Functions for GPU Rendering", JCGT 9(3), 2020), their PCG hash
# for two 32-bit inputs: the LCG step of Numerical Recipes (Press et al., multiplier 1664525,
# increment 1013904223) on both words, then two rounds of cross-multiplication and a 16-bit
# xorshift. Handed to pattern.glsl as #defines (pattern_defines), so this is the only copy.
PCG_MULTIPLIER = 1664525
PCG_INCREMENT = 1013904223

# Interleaved gradient noise (Jimenez, "Next Generation Post Processing in Call of Duty: Advanced
# Warfare", SIGGRAPH 2014): ign(x, y) = fract(IGN_SCALE * fract(IGN_X * x + IGN_Y * y)). We
# evaluate it in 0.32 fixed point (pattern_defines), so that the GPU and the NumPy twin agree bit
# for bit; in float, a fused multiply-add on one side moves the inner fract by an ulp, which the
# factor 52.98 turns into a visibly different rotation.
IGN_X = 0.06711056
IGN_Y = 0.00583715
IGN_SCALE = 52.9829189


def pcg2d(x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """PCG2D of uint32 arrays (wrapping arithmetic), bit for bit ``sso_pcg2d`` in pattern.glsl."""
    m, c = np.uint32(PCG_MULTIPLIER), np.uint32(PCG_INCREMENT)
    x = np.asarray(x, np.uint32) * m + c
    y = np.asarray(y, np.uint32) * m + c
    x = x + y * m
    y = y + x * m
    x, y = x ^ (x >> np.uint32(16)), y ^ (y >> np.uint32(16))
    x = x + y * m
    y = y + x * m
    x, y = x ^ (x >> np.uint32(16)), y ^ (y >> np.uint32(16))
    return x, y


def ign_fixed_point() -> tuple[int, int, int, int]:
    """IGN's constants in 0.32 fixed point: (x step, y step, whole part of the scale, fraction
    of the scale), for ``fract(s·f) = (whole·F + ⌊fraction·F / 2³²⌋) mod 2³²`` with F = f·2³²."""
    whole = int(IGN_SCALE)
    return (
        round(IGN_X * 2**32),
        round(IGN_Y * 2**32),
        whole,
        round((IGN_SCALE - whole) * 2**32),
    )


def pattern_key(seed: int, band: str, frame: int = 0) -> np.ndarray:
    """(2,) uint32: the per-(seed, band, frame) shift of the ``hash`` and ``ign`` pattern, itself
    PCG2D of (seed, band index + 3 · frame), so that bands, seeds and the frames of temporal
    accumulation see unrelated parts of the pattern (frame 0: the still image's key)."""
    y = BANDS.index(band) + len(BANDS) * int(frame)
    x, y = pcg2d(np.array([int(seed) & 0xFFFFFFFF]), np.array([y & 0xFFFFFFFF]))
    return np.array([x[0], y[0]], np.uint32)


# Golden-ratio sequence (Weyl's equidistribution; the golden ratio is the "most irrational"
# number, so any N consecutive terms of fract(f / phi) split the unit interval into gaps of at
# most three lengths, the most even of all 1-D sequences): the tile pattern's turn per frame.
GOLDEN_FRACTION = (math.sqrt(5.0) - 1.0) / 2.0


def frame_angle(frame: int) -> float:
    """Radians by which the ``tile`` pattern turns at ``frame`` of temporal accumulation:
    2π · fract(frame · φ⁻¹), so that the rotations of consecutive frames interleave evenly."""
    return 2.0 * math.pi * ((int(frame) * GOLDEN_FRACTION) % 1.0)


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
    )


# Upsampling tolerance (joint bilateral upsampling, Kopf et al. 2007, with the tangent-plane
# weight of depth-aware AO upsamplers such as HBAO's and Filament's): a band texel counts as the
# same surface when it lies within two band texels' width of the pixel's tangent plane (Tukey's
# biweight: full weight on the plane, none beyond); two, so that the 2x2 footprint of a curved or
# steeply slanted surface still finds its own texels.
UPSAMPLE_TAU = 2.0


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


# Filter tolerance: a neighbour counts as the same surface while it lies within FILTER_TAU band
# texels of P's tangent plane (the footprint of one band texel at P's depth, as UPSAMPLE_TAU);
# the weight falls to 0 there (Tukey's biweight), so nothing crosses a depth edge.
FILTER_TAU = 1.0
# Normal agreement: max(0, n·n_q)^8 (three squarings): 0.89 at 10°, 0.32 at 30°, 0.06 at 45°, so
# the filter stops at creases, where the obscurance changes fastest.
FILTER_NORMAL_SQUARINGS = 3
# Ridge of the filter's local line (tap², the guided filter's epsilon, He et al. 2010): the slope
# is cov(o, v) / (var(o) + ridge). A full window of radius 3 has var(o) = 2.5, a one-sided one 1,
# so a quarter leaves real windows nearly unbiased and stops a window of two taps (var 0.25)
# from extrapolating more than half the slope it sees. Chosen on the crease of
# tests/test_analytic.py: the depth of its profile with low/mid radius 3 is 0.131 unfiltered,
# 0.096 with a plain weighted mean, 0.113 with ridge 1 and 0.122 with 0.25.
FILTER_RIDGE = 0.25


def filter_plateau(radius: int, tile: int = ROTATION_TILE) -> int:
    """Height of the filter's trapezoid of spatial weights min(R + 1 − |o|, plateau).

    The trapezoid is a box of width a convolved with a box of width b, a + b − 1 = 2R + 1 taps,
    a = min(tile, 2R + 2 − tile): a box as wide as the rotation tile, whose spectrum is zero at
    the tile's period and its harmonics, so from R = tile / 2 on the tile is cancelled exactly on
    a plane, and the other box tapers the weights to the window's edge (R = 3: the tent 1 2 3 4
    3 2 1; R = 2: 1 2 2 2 1). Below that the window cannot hold the tile: a plain tent.
    """
    a = min(tile, 2 * radius + 2 - tile)
    return a if a >= 1 else radius + 1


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


# History tolerance: a history texel is the same surface as P's previous position while it lies
# within TEMPORAL_TAU band texels of that texel's tangent plane (Tukey's biweight, as the
# filter's FILTER_TAU): motion vectors are exact for rigid motion, so one texel is ample, and a
# disocclusion (the wall behind an object that moved) is farther by the object's depth.
TEMPORAL_TAU = 1.0
# Normal agreement of history and P: max(0, n·n_h)^8 (three squarings, as the filter's): 0.89 at
# 10°, 0.32 at 30°; a rolling sphere turns its facets by a few degrees a frame.
TEMPORAL_NORMAL_SQUARINGS = 3
# History is clamped into the range of the current frame's band over the (2r + 1)² texels
# around P (neighbourhood clamping, Karis, "High-Quality Temporal Supersampling", SIGGRAPH 2014):
# history that the present no longer supports (a contact shadow whose occluder moved away) is
# pulled to the nearest value the present still shows, not dragged for N frames. The range must
# be as wide as one frame's noise, or it biases a converged mean: the paper's estimator reads
# 1 (open) wherever a frame's samples find no occluder, so where occluders are rare all 9 texels
# of a 3 x 3 range can be 1 and pull the dark mean up. Measured on the default scene, still
# camera, 96 x 72, 12 frames, unfiltered: the mean offset from the frames' own mean is +0.011
# (high band) with radius 1, +0.003 with 2 (25 texels), +0.0006 with 3
# (test_still_accumulation_is_the_mean_of_its_frames); 2 costs 16 more band fetches a texel.
TEMPORAL_CLAMP_RADIUS = 2
# A history keeps its whole length where at least half of its bilinear footprint is P's surface
# (SVGF, Schied et al. 2017, keeps any history with valid taps; a coarse band texel beside a
# crease has a quarter to a half of its footprint on the other face every frame, and shortening
# it there each frame kept the low band's median history at 10 of 16 frames), and a
# proportionally shorter one below: the wall beside the silhouette of an object that moved off
# it reaches its history only through a sliver of the footprint, and starts nearly afresh.
TEMPORAL_COVERAGE = 0.5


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


@dataclass(frozen=True)
class VoxelConstants(UniformBlock):
    """Packed constants of the voxel grid (``voxelize.*``, ``voxel_obscurance.frag``; twins
    ``reference.voxelize``, ``reference.voxel_obscurance``).

    ``to_world`` rows (3 x vec4) take a camera-space point (x, y, z, 1) to world space (the
    inverse view); ``origin`` (xyz) is the grid's lowest corner in world units, ``dims`` (xyz)
    its cells per axis, ``cell_size`` a cell's side. Rays start ``start`` cells (one cell diagonal,
    √3) out along P's normal, so that they leave the cells of P's own surface, and march at most
    ``steps`` cells (the DDA's loop bound, a ``#define``).
    """

    BLOCK: ClassVar[str] = "VoxelConstants"
    LAYOUT: ClassVar[tuple[tuple[str, str], ...]] = (
        ("vec4[]", "to_world"),
        ("vec4", "origin"),
        ("vec4", "dims"),
        ("float", "cell_size"),
        ("float", "start"),
    )
    to_world: np.ndarray  # (3, 4) float32
    origin: np.ndarray  # (4,) float32
    dims: np.ndarray  # (4,) float32, whole numbers
    cell_size: float
    start: float = math.sqrt(3.0)
    steps: int = 1

    @property
    def shape(self) -> tuple[int, int, int]:
        return tuple(int(d) for d in self.dims[:3])


def voxel_constants(
    settings: SSOSettings, bounds: np.ndarray, view: np.ndarray, d_max: float
) -> VoxelConstants:
    """The grid of ``settings.voxel_resolution`` over ``bounds`` (this frame's scene) and the
    low band's ray march for a camera of ``view`` (4, 4) and reach ``d_max`` (world units)."""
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
        steps=steps,
    )


def voxel_defines(c: BandConstants, v: VoxelConstants) -> dict[str, object]:
    """Defines of ``voxel_obscurance.frag``."""
    return {
        **enum_defines(Transfer),
        **pattern_defines(c),
        "SSO_SAMPLES": c.samples,
        "SSO_TRANSFER": int(c.transfer),
        "SSO_VOXEL_STEPS": int(v.steps),
    }
