"""The user's settings: :class:`SSOSettings` (with its bands, :mod:`.bands`), the named presets,
and :func:`knobs`, the settings that change what given settings draw.
"""

from __future__ import annotations

import dataclasses
import enum
import json
from dataclasses import dataclass
from typing import Any

from ..errors import SettingsError
from .bands import (
    DEFAULT_HIGH,
    DEFAULT_LOW,
    DEFAULT_MID,
    PAPER_BANDS,
    BandSettings,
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
    normalised,
    setting,
    specs,
)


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
    transfer: Transfer = setting(
        Transfer.SQRT,
        "transfer function rho(d): sqrt (paper), linear, exp, ao",
        choices=Transfer,
    )
    estimator: Estimator = setting(
        Estimator.HORIZON,
        "paper: mean over accepted samples; hemisphere: every sample counts, "
        "open ones as 1; horizon: slices of the depth buffer with sector bitmasks, "
        "consistent with the height-field reference; the peers, each from its paper "
        "(docs/algorithm.md): ssao (Crytek 2007), hbao (NVIDIA 2008), sao (Alchemy AO / SAO "
        "2011-12), gtao (Activision 2016)",
        choices=Estimator,
    )
    thickness: float = setting(
        0.0,
        "assumed thickness of what the depth buffer shows, behind each visible point "
        "(estimator horizon; 0: thin shells, as the height-field reference assumes; large: "
        "solid, as horizon-based AO assumes)",
        unit="x d_max",
        lo=0.0,
        hi=1000.0,
        applies=(Estimator.HORIZON,),
    )
    falloff: Falloff = setting(
        Falloff.OWN,
        "how the peer estimators weigh an occluder at distance d: own (each paper's falloff) "
        "or transfer (the band's, 1 - rho(d / d_max))",
        choices=Falloff,
        applies=(Estimator.HBAO, Estimator.SAO, Estimator.GTAO),
    )
    combine: Combine = setting(
        Combine.PRODUCT,
        "band combination: product, min, mean (weighted by --BAND-weight)",
        choices=Combine,
    )
    pattern: Pattern = setting(
        Pattern.IGN,
        "per-pixel sample pattern: tile (a repeated 4x4 table of rotations, as the "
        "paper's random-number texture), hash (PCG2D hash of pixel, seed and band: rotation "
        "and radius offset, no period), ign (interleaved gradient noise, Jimenez 2014)",
        choices=Pattern,
    )
    # 0.5: the final image's error against a one-bounce reference (docs/quality.md, "Colour
    # bleeding", benchmarks/bleeding_choice.py) is lowest there, normalised.
    bleeding: float = setting(
        0.5,
        "colour bleeding strength: 0 gives grey obscurance, 1 the occluder's full diffuse colour",
        lo=0.0,
        hi=1.0,
        off_flag="--no-bleeding",
        off_help="grey obscurance (--bleeding 0)",
    )
    normalize_bleeding: bool = setting(
        True,
        "divide each occluder's colour by the scene's mean albedo (the average "
        "reflectivity of Iones et al. 2003), so that a grey scene gives plain obscurance "
        "and dark scenes are not darkened twice; off: the occluder's raw colour",
    )
    bias: float = setting(
        0.002,
        "a sample must rise above P's tangent plane by this fraction of "
        "d_max (keeps flat surfaces from occluding themselves)",
        unit="x d_max",
        lo=0.0,
        hi=0.5,
        widget=Widget.SLIDER,
    )
    ambient: float = setting(0.85, "ambient light intensity", lo=0.0, hi=16.0)
    ambient_color: tuple[float, float, float] = setting(
        (1.0, 1.0, 1.0), "ambient light colour, linear RGB", kind=Kind.COLOUR
    )
    direct: float = setting(
        0.35,
        "direct (directional, unshadowed) light intensity; 0 turns it off",
        lo=0.0,
        hi=16.0,
        off_flag="--no-direct",
        off_help="no direct light (--direct 0)",
    )
    light_dir: tuple[float, float, float] = setting(
        (-0.4, 0.75, 0.55),
        "direction toward the direct light in camera space (x right, y up, z back)",
        kind=Kind.DIRECTION,
    )
    background: tuple[float, float, float] = setting(
        (0.02, 0.022, 0.03), "background colour of the final image, linear RGB", kind=Kind.COLOUR
    )
    smooth_normals: bool = setting(
        False,
        "use smooth vertex normals instead of flat per-face normals "
        "(shows why the paper uses flat ones)",
    )
    cull_back_faces: bool = setting(
        False,
        "skip triangles that face away from the camera in the G-buffer (a closed "
        "model's back half: less rasterisation); off by default, since single-sided open "
        "geometry (banners, leaves, a lone wall) vanishes seen from behind",
    )
    # The patterns use 32 bits of the seed: a larger one would wrap silently.
    seed: int = setting(
        0, "seed of the sample pattern", lo=0, hi=2**32, hi_open=True, widget=Widget.INPUT
    )
    temporal: bool = setting(
        False,
        "temporal accumulation: blend each band with its history reprojected from "
        "the previous frame (motion vectors), rejected where the surface is not the same "
        "(disocclusion); the sample pattern turns every frame, so a still view converges "
        "to many more samples; any change of settings, scene or size starts afresh",
        # On for sequences: docs/quality.md ("Issue 6: temporal accumulation") measured it
        # steadier and closer to the reference on most animated frames, while a single frame
        # gains nothing from it (its first frame is the still image) and would pay its passes.
        sequence_default=True,
        default_text="off for a single frame; on by default for sequences (view, animate, "
        "render --frames N > 1) unless --no-temporal",
    )
    temporal_frames: int = setting(
        16,
        "history length cap of temporal accumulation: the newest frame weighs at least 1/N "
        "(longer: smoother, slower to follow change)",
        unit="frames",
        lo=1,
        hi=256,
    )
    low_source: LowSource = setting(
        LowSource.AUTO,
        "where the low band finds its occluders: screen (the depth buffer, one "
        "layer), voxels (the depth buffer within --voxel-near of the reach, beyond it a "
        "voxel grid of the whole scene kept between frames and traced with --low-samples "
        "cosine-weighted rays per pixel: occluders off screen and behind the first surface "
        "count) or auto (voxels wherever the scene's geometry is at hand, screen on a "
        "G-buffer alone)",
        choices=LowSource,
    )
    voxel_resolution: int = setting(
        128,
        "cells along the longest side of the scene's voxel grid (--low-source voxels); "
        "GPU memory 8 bytes a cell",
        unit="cells",
        lo=8,
        hi=512,
        applies=(LowSource.VOXELS, LowSource.AUTO),
    )
    # 0 by default: the product of the screen's near field and the grid's far field counts a
    # near hit and the far one behind it both, and measured on the nine scenes of docs/voxels.md
    # the grid alone comes out nearer the scene reference (pooled combined MAE).
    voxel_near: float = setting(
        0.0,
        "share of the low band's reach taken from the depth buffer (--low-source voxels): the "
        "grid's rays count hits from there on, times the screen's band within it; 0: the grid "
        "alone",
        unit="x d_max",
        lo=0.0,
        hi=1.0,
        applies=(LowSource.VOXELS, LowSource.AUTO),
    )

    def __post_init__(self) -> None:
        for name, value in normalised(self).items():
            object.__setattr__(self, name, value)

    def band(self, name: str) -> BandSettings:
        if name not in BANDS:  # getattr gave AttributeError (issue 23)
            raise SettingsError(
                f"unknown band '{name}'", f"use one of {', '.join(BANDS)}", key=str(name)
            )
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
        band = self.band(name)
        _check_keys(type(band), changes, f"{name}.")
        return dataclasses.replace(self, **{name: dataclasses.replace(band, **changes)})

    def validate(self) -> SSOSettings:
        for name in BANDS:
            self.band(name).validate(name)
        check_settings(self, "")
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
        kwargs: dict[str, Any] = {}
        for key, value in data.items():
            if key not in known:
                raise SettingsError(
                    f"unknown setting '{key}'",
                    f"use one of {', '.join(sorted(known | {'preset'}))}",
                )
            if key in BANDS:
                band_known = {f.name for f in dataclasses.fields(base.band(key))}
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
        low_source=LowSource.SCREEN,  # the paper's low band is screen space like the others
        **PAPER_BANDS,
    )


#: Named settings: what ``--preset NAME`` starts from (flags and files change it from there).
PRESETS: dict[str, Any] = {"default": SSOSettings, "paper": _paper}


def _default_band(name: str) -> BandSettings:
    return {"low": DEFAULT_LOW, "mid": DEFAULT_MID, "high": DEFAULT_HIGH}[name]


def band_method(settings: SSOSettings, band: str) -> Method:
    """What draws ``band`` under ``settings``: the estimator, or for the low band a low source
    other than the screen (``--low-source voxels``)."""
    if band == "low" and settings.low_source != LowSource.SCREEN:
        return settings.low_source
    return settings.estimator


def knobs(settings: SSOSettings, band: str | None = None) -> tuple[SettingSpec, ...]:
    """The settings that change what ``settings`` draw, in declaration order.

    With ``band``: that band's knobs for the method drawing it (:func:`band_method`; the horizon
    estimator reads ``slices`` and ``steps``, the paper's ``samples``). Without: the method and
    lighting settings that some enabled band's method reads (``thickness`` only for the horizon
    estimator, ``voxel_resolution`` only for the voxel low band). The one list ``--help``, the
    viewer's panel and a notebook's widgets show; every declared setting keeps its flag and key.
    """
    if band is not None:
        method = [band_method(settings, band)]
        return tuple(s for s in specs(settings.band(band)) if s.applies_to(method))
    # A list, not a set: Estimator.HORIZON == LowSource.AUTO as IntEnums (both 2).
    methods = [band_method(settings, b) for b in BANDS if settings.band(b).enabled]
    return tuple(s for s in specs(settings) if s.applies_to(methods))


def _check_keys(cls: type, keys: Any, prefix: str = "") -> None:
    """An unknown keyword is a SettingsError naming it (its ``key``), not the dataclass's raw
    TypeError (issue 23: SSOSettings(bogus=1), replace_band('low', slicez=4))."""
    known = {f.name for f in dataclasses.fields(cls)}
    for key in keys:
        if key not in known:
            raise SettingsError(
                f"unknown setting '{prefix}{key}'",
                f"use one of {', '.join(sorted(known))}",
                key=f"{prefix}{key}",
            )


def _keys_checked(cls: type) -> None:
    """Wrap the dataclass's __init__ (which dataclasses.replace calls too) in _check_keys."""
    init = cls.__init__

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        _check_keys(cls, kwargs)
        init(self, *args, **kwargs)

    __init__.__doc__, __init__.__wrapped__ = init.__doc__, init  # type: ignore[attr-defined]
    cls.__init__ = __init__  # type: ignore[method-assign]


_keys_checked(BandSettings)
_keys_checked(SSOSettings)
