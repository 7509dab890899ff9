"""The settings' vocabulary: the bands, the enumerations, and :class:`SettingSpec`, the one
description of a setting (kind, range, unit, help, the methods it applies to, its panel widget)
that validation, the command line, TOML files and the viewer's panel all read.

A setting is declared once, as a dataclass field made by :func:`setting`::

    samples: int = setting(12, "samples per pixel", unit="samples", lo=1, hi=256,
                           applies=(Estimator.PAPER, Estimator.HEMISPHERE, LowSource.VOXELS))

and :func:`specs` lists a settings class's declarations, each with its name and default.
"""

from __future__ import annotations

import dataclasses
import enum
import math
from collections.abc import Iterable
from dataclasses import dataclass, field
from typing import Any, Union

import numpy as np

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
    #: The peers, each an estimator of a band from its paper (docs/algorithm.md, "The
    #: screen-space AO family"; ``passes.registry``): Crytek SSAO (Mittring 2007),
    SSAO = 3
    HBAO = 4  #: horizon-based AO (Bavoil, Sainz, Dimitrov 2008),
    SAO = 5  #: Alchemy AO's estimator on SAO's spiral and depth mips (McGuire et al. 2011, 2012),
    GTAO = 6  #: ground-truth-based AO (Jimenez, Wu, Pesce, Jarabo 2016).


class Falloff(enum.IntEnum):
    """How a peer estimator (ssao, hbao, sao, gtao) weighs an occluder at distance d."""

    OWN = 0  #: its paper's own falloff (docs/algorithm.md, "The screen-space AO family").
    TRANSFER = 1  #: the band's transfer: 1 − ρ(d / d_max) inside d_max, 0 beyond.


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
    #: The near range from the depth buffer, the rest from a voxel grid of the whole scene kept
    #: between frames (``voxelize.*``), traced per pixel (``voxel_obscurance.frag``): sees
    #: behind the camera, above the frame and behind the first visible surface.
    VOXELS = 1
    #: VOXELS wherever the renderer has the scene's geometry, SCREEN on a G-buffer alone
    #: (``compute_obscurances``); a map's settings record the source that drew it.
    AUTO = 2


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


#: What draws a band: an estimator over the depth buffer, or for the low band a low source other
#: than the screen (the voxel tracer). A setting's ``applies`` names the methods that read it.
Method = Union[Estimator, LowSource]  # noqa: UP007 (a runtime alias: Python 3.10 has no |)


class Kind(enum.Enum):
    """What values a setting takes (and so how it is checked, read from TOML and parsed)."""

    SWITCH = "switch"  #: true or false.
    COUNT = "count"  #: a whole number in [lo, hi].
    NUMBER = "number"  #: a finite real number in its range; None too when the default is None.
    CHOICE = "choice"  #: a member of ``choices`` (an enum), written as its lower-case name.
    COLOUR = "colour"  #: linear RGB: three finite values >= 0.
    DIRECTION = "direction"  #: a non-zero finite 3-vector.


class Widget(enum.Enum):
    """How a panel draws a setting (the viewer's ImGui panel; a notebook's widgets alike)."""

    CHECKBOX = "checkbox"  #: on or off.
    SLIDER = "slider"  #: a linear slider over [lo, hi] (whole numbers for a count).
    LOG_SLIDER = "log_slider"  #: a logarithmic slider over [lo, hi]: for ranges of 100x or more.
    INPUT = "input"  #: a number typed in (a count too wide for a slider, e.g. a seed).
    COMBO = "combo"  #: one of the choices.
    COLOUR = "colour"  #: a colour picker (linear RGB).
    DIRECTION = "direction"  #: three draggable components.
    #: A switch and a slider: off sets 0, on gives back the strength last used.
    STRENGTH = "strength"
    #: An optional length in world units: a switch (unset: None) and a logarithmic slider over
    #: LENGTH_SPAN scene diagonals.
    LENGTH = "length"


#: The span of a :attr:`Widget.LENGTH` slider, in scene diagonals (a reach from a ten-thousandth
#: of the scene to ten times its size covers every band a user has asked for).
LENGTH_SPAN = (1e-4, 10.0)


@dataclass(frozen=True)
class SettingSpec:
    """The one description of a setting: everything the flags, the TOML reader and writer, the
    validation and the panel know about it. Made by :func:`setting`; :func:`specs` fills in
    ``name`` and ``default`` from the dataclass field.

    ``applies``: the methods (:data:`Method`) that read the setting; empty: every method.
    ``off_flag``: a flag that turns the setting off (False, or 0 for a number), e.g.
    ``"--no-{prefix}"``; a switch with one has that flag alone. ``default_text``: the default in
    words, in place of "default VALUE" where the value alone would mislead. ``overridden_by``:
    another field of the same class that, when set, leaves this one unused (greyed out).
    ``sequence_default``: the value for a sequence of frames (``view``, ``animate``, ``render
    --frames N`` with N > 1) where no flag, file or preset gives one; None: the default.
    """

    help: str
    kind: Kind
    widget: Widget
    unit: str = ""
    lo: float | None = None
    hi: float | None = None
    lo_open: bool = False
    hi_open: bool = False
    choices: type[enum.Enum] | None = None
    applies: tuple[Method, ...] = ()
    off_flag: str = ""
    off_help: str = ""
    default_text: str = ""
    overridden_by: str = ""
    sequence_default: Any = None
    name: str = ""
    default: Any = None

    @property
    def optional(self) -> bool:
        """None is a value (unset), as in ``dmax_abs``."""
        return self.default is None

    def applies_to(self, methods: Iterable[Method]) -> bool:
        """Whether any of ``methods`` reads this setting. By identity: the methods are members of
        two IntEnums, whose equal values (``Estimator.PAPER == LowSource.SCREEN``) are not the
        same method."""
        return not self.applies or any(m is a for m in methods for a in self.applies)

    def range_text(self) -> str:
        """``(0, 90]``, ``[0, 2^32)``; "" for an unbounded number or a non-number."""
        if self.kind not in (Kind.COUNT, Kind.NUMBER) or (self.lo is None and self.hi is None):
            return ""
        left = "(" if self.lo_open else "["
        right = ")" if self.hi_open else "]"
        lo = "-inf" if self.lo is None else _bound_text(self.lo)
        hi = "inf" if self.hi is None else _bound_text(self.hi)
        return f"{left}{lo}, {hi}{right}"

    def value_text(self, value: Any) -> str:
        """A value in words: ``sqrt``, ``on``, ``1, 1, 1``, ``0.05``, ``unset``."""
        if value is None:
            return "unset"
        if isinstance(value, enum.Enum):
            return value.name.lower()
        if isinstance(value, bool):
            return "on" if value else "off"
        if isinstance(value, (tuple, list)):
            return ", ".join(f"{x:g}" for x in value)
        return str(value)

    def applies_text(self) -> str:
        """The methods that read the setting, in words ("" for every method):
        ``"estimator horizon"``, ``"estimators paper, hemisphere; low source voxels"``."""
        parts = []
        for family in (Estimator, LowSource):
            names = [m.name.lower() for m in self.applies if isinstance(m, family)]
            if names:
                word = "estimator" if family is Estimator else "low source"
                parts.append(f"{word}{'s' if len(names) > 1 else ''} {', '.join(names)}")
        return "; ".join(parts)

    def describe(self, default: Any) -> str:
        """One line for ``--help`` and a TOML comment: help, unit, range or choices, the default
        given (a band's own: the bands' defaults differ), and the methods that read it."""
        unit = f" [{self.unit}]" if self.unit else ""
        if self.choices is not None:
            rng = "one of " + ", ".join(m.name.lower() for m in self.choices)
        else:
            rng = self.range_text()
        words = self.default_text or f"default {self.value_text(default)}"
        applies = self.applies_text()
        read_by = f" (read by {applies})" if applies else ""
        return f"{self.help}{unit}{'; ' + rng if rng else ''}; {words}{read_by}"

    def check(self, value: Any, key: str) -> None:
        """Raise :class:`SettingsError` (carrying ``key``) unless ``value`` is one this setting
        takes."""
        _CHECKS[self.kind](self, value, key)


def _bound_text(v: float) -> str:
    """A range's end: a power of two from 2^16 on as such (a seed's 32 bits), else ``%g``."""
    if float(v).is_integer() and v >= 2**16 and int(v) & (int(v) - 1) == 0:
        return f"2^{int(v).bit_length() - 1}"
    return f"{v:g}"


def _outside(spec: SettingSpec, value: float) -> bool:
    bad = False
    if spec.lo is not None:
        bad |= value <= spec.lo if spec.lo_open else value < spec.lo
    if spec.hi is not None:
        bad |= value >= spec.hi if spec.hi_open else value > spec.hi
    return bad


def _check_switch(spec: SettingSpec, value: Any, key: str) -> None:
    if not isinstance(value, (bool, np.bool_)):
        raise SettingsError(
            f"{{setting}} {value!r:.40} is not on or off", "give true or false", key
        )


def _check_count(spec: SettingSpec, value: Any, key: str) -> None:
    whole = isinstance(value, (int, np.integer)) and not isinstance(value, (bool, np.bool_))
    if not whole or _outside(spec, value):
        rng = spec.range_text()
        raise SettingsError(
            f"{{setting}} {value!r:.40} is not a whole number{' in ' + rng if rng else ''}",
            f"give a whole number in that range ({spec.help.rstrip('.')})",
            key,
        )


def _check_number(spec: SettingSpec, value: Any, key: str) -> None:
    if value is None and spec.optional:
        return
    real = isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(
        value, (bool, np.bool_)
    )
    if not real:
        raise SettingsError(f"{{setting}} {value!r:.40} is not a number", "give a number", key)
    if not math.isfinite(float(value)) or _outside(spec, value):
        unit = f" {spec.unit}" if spec.unit else ""
        raise SettingsError(
            f"{{setting}} = {value:g} is outside {spec.range_text()}{unit}",
            f"give a value in that range ({spec.help.rstrip('.')})",
            key,
        )


def _check_choice(spec: SettingSpec, value: Any, key: str) -> None:
    if not isinstance(value, spec.choices):  # type: ignore[arg-type]
        _choice(spec.choices, value)  # type: ignore[arg-type]


def _vector(value: Any) -> np.ndarray | None:
    try:
        v = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError):
        return None
    return v if v.shape == (3,) and np.isfinite(v).all() else None


def _check_colour(spec: SettingSpec, value: Any, key: str) -> None:
    v = _vector(value)
    if v is None or (v < 0).any():
        raise SettingsError("{setting} must be three finite values >= 0", "give it as R,G,B", key)


def _check_direction(spec: SettingSpec, value: Any, key: str) -> None:
    v = _vector(value)
    if v is None or not np.linalg.norm(v) > 0:
        raise SettingsError("{setting} must be a non-zero finite 3-vector", "give it as X,Y,Z", key)


_CHECKS = {
    Kind.SWITCH: _check_switch,
    Kind.COUNT: _check_count,
    Kind.NUMBER: _check_number,
    Kind.CHOICE: _check_choice,
    Kind.COLOUR: _check_colour,
    Kind.DIRECTION: _check_direction,
}


def _kind_of(default: Any, choices: type[enum.Enum] | None) -> Kind:
    if choices is not None:
        return Kind.CHOICE
    for python_type, kind in ((bool, Kind.SWITCH), (int, Kind.COUNT), (float, Kind.NUMBER)):
        if isinstance(default, python_type):
            return kind
    raise TypeError(f"give the kind of a setting whose default is {default!r}")


def _widget_of(kind: Kind, lo: float | None, hi: float | None, off_flag: str) -> Widget:
    fixed = {
        Kind.SWITCH: Widget.CHECKBOX,
        Kind.CHOICE: Widget.COMBO,
        Kind.COLOUR: Widget.COLOUR,
        Kind.DIRECTION: Widget.DIRECTION,
    }
    if kind in fixed:
        return fixed[kind]
    if hi is None:
        return Widget.INPUT
    if off_flag:
        return Widget.STRENGTH
    # A range of 100x or more (or down to 0) is logarithmic: the small end gets its share.
    wide = lo is None or lo <= 0 or hi / lo >= 100
    return Widget.LOG_SLIDER if wide else Widget.SLIDER


def setting(
    default: Any,
    help: str,
    *,
    kind: Kind | None = None,
    unit: str = "",
    lo: float | None = None,
    hi: float | None = None,
    lo_open: bool = False,
    hi_open: bool = False,
    choices: type[enum.Enum] | None = None,
    applies: tuple[Method, ...] = (),
    widget: Widget | None = None,
    off_flag: str = "",
    off_help: str = "",
    default_text: str = "",
    overridden_by: str = "",
    sequence_default: Any = None,
) -> Any:
    """A settings dataclass field with its :class:`SettingSpec`: the only place a setting is
    described. ``kind`` follows from the default (bool, int, float) or ``choices``; give it for
    vectors and for a default of None. ``widget`` follows from the kind and the range."""
    kind = kind or _kind_of(default, choices)
    spec = SettingSpec(
        help=help,
        kind=kind,
        widget=widget or _widget_of(kind, lo, hi, off_flag),
        unit=unit,
        lo=lo,
        hi=hi,
        lo_open=lo_open,
        hi_open=hi_open,
        choices=choices,
        applies=tuple(applies),
        off_flag=off_flag,
        off_help=off_help,
        default_text=default_text,
        overridden_by=overridden_by,
        sequence_default=sequence_default,
    )
    return field(default=default, metadata={"spec": spec})


def specs(cls: Any) -> tuple[SettingSpec, ...]:
    """The settings a settings dataclass (class or instance) declares, in declaration order,
    each with its ``name`` and ``default``; fields without a spec (the bands) are left out."""
    return tuple(
        dataclasses.replace(f.metadata["spec"], name=f.name, default=f.default)
        for f in dataclasses.fields(cls)
        if "spec" in f.metadata
    )


def check_settings(obj: Any, prefix: str) -> None:
    """Check every declared setting of ``obj`` (a settings dataclass instance) against its
    spec; the error carries the setting's key (``prefix.name``)."""
    for spec in specs(obj):
        spec.check(getattr(obj, spec.name), setting_key(prefix, spec.name))


def normalised(obj: Any) -> dict[str, Any]:
    """The values of ``obj``'s choices as enum members and its vectors as float tuples, the form
    ``__post_init__`` stores (an unknown choice raises :class:`SettingsError`)."""
    out: dict[str, Any] = {}
    for spec in specs(obj):
        value = getattr(obj, spec.name)
        if spec.kind is Kind.CHOICE:
            out[spec.name] = _choice(spec.choices, value)  # type: ignore[arg-type]
        elif spec.kind in (Kind.COLOUR, Kind.DIRECTION) and _vector(value) is not None:
            out[spec.name] = tuple(float(v) for v in value)
    return out


def setting_key(prefix: str, name: str) -> str:
    """The settings key of a field (its TOML name): ``setting_key('low', 'dmax') == 'low.dmax'``;
    :class:`~obscurances.errors.SettingsError` carries it, each front end words it."""
    return f"{prefix}.{name}" if prefix else name


def flag_name(prefix: str, name: str) -> str:
    """The CLI flag of a settings field: ``flag_name('low', 'dmax') == '--low-dmax'``."""
    stem = name.replace("_", "-")
    return f"--{prefix}-{stem}" if prefix else f"--{stem}"
