"""The settings' vocabulary: the bands, the enumerations, and the field metadata (unit, range,
help) that validation, the command line, TOML files and the viewer's panel all read.
"""

from __future__ import annotations

import dataclasses
import enum
import math
from dataclasses import field
from typing import Any

from ..errors import SettingsError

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
                f"{{setting}} = {value:g} is outside {_range_text(meta)}{unit}",
                f"give a value in that range ({meta['help'].rstrip('.')})",
                key=setting_key(prefix, f.name),
            )


def setting_key(prefix: str, name: str) -> str:
    """The settings key of a field (its TOML name): ``setting_key('low', 'dmax') == 'low.dmax'``;
    :class:`~obscurances.errors.SettingsError` carries it, each front end words it."""
    return f"{prefix}.{name}" if prefix else name


def flag_name(prefix: str, name: str) -> str:
    """The CLI flag of a settings field: ``flag_name('low', 'dmax') == '--low-dmax'``."""
    stem = name.replace("_", "-")
    return f"--{prefix}-{stem}" if prefix else f"--{stem}"
