"""The settings as the notebook viewer's controls: one description per setting, made from its
:class:`~obscurances.settings.fields.SettingSpec` (the declaration the flags, the TOML keys and
the window's panel read), sent to the browser as JSON; and a value coming back, made a setting.

Every declared setting has a control (its key, ``low.dmax`` or ``transfer``, is its TOML key);
the tooltip is its line of ``--help`` (help, unit, range, default) and its flag. Those the
current method does not read (:func:`~obscurances.settings.options.knobs`) are listed in
:func:`unused` and greyed out.
"""

from __future__ import annotations

import enum
from typing import Any

from ..errors import SettingsError
from ..settings import BANDS, BandSettings, SSOSettings, setting_key
from ..settings.fields import LENGTH_SPAN, Kind, SettingSpec, Widget, specs
from ..settings.options import knobs
from ..viewer.panel import setting_flag

#: The group of the settings that are not a band's, as the window's panel names it.
METHOD_GROUP = "method and lighting"


def _groups() -> list[tuple[str, tuple[SettingSpec, ...]]]:
    """(prefix, specs) per group: each band's, then the method's and lighting's."""
    return [(band, specs(BandSettings)) for band in BANDS] + [("", specs(SSOSettings))]


def to_json(value: Any) -> Any:
    """A setting's value as JSON: a choice by its lower-case name, a vector as a list."""
    if isinstance(value, enum.Enum):
        return value.name.lower()
    if isinstance(value, tuple):
        return [float(v) for v in value]
    return value


def _tooltip(spec: SettingSpec, prefix: str, default: Any) -> str:
    """The setting's line of ``--help`` (help, unit, range, default, the methods that read it)
    and the flag that sets it, as the window's panel names it (a strength's off flag too)."""
    flags = [setting_flag(spec, prefix)]
    if spec.off_flag and spec.kind is not Kind.SWITCH:
        flags.append(spec.off_flag.format(prefix=prefix))
    return f"{spec.describe(default)}\nflag: {', '.join(flags)}"


def controls(settings: SSOSettings, diagonal: float) -> list[dict[str, Any]]:
    """One JSON description per setting, in the panel's order (the bands, then the method):
    ``key``, ``group``, ``label``, ``widget`` (:class:`~obscurances.settings.fields.Widget`'s
    value), ``kind``, ``min``/``max`` for sliders, ``choices``, ``default`` and ``tip``.
    ``diagonal``: the scene's, in world units (a length's slider spans LENGTH_SPAN of it)."""
    defaults = SSOSettings()
    out = []
    for prefix, group in _groups():
        for spec in group:
            default = getattr(defaults.band(prefix) if prefix else defaults, spec.name)
            c: dict[str, Any] = {
                "key": setting_key(prefix, spec.name),
                "group": f"{prefix}-frequency band" if prefix else METHOD_GROUP,
                "label": spec.name.replace("_", " "),
                "widget": spec.widget.value,
                "kind": spec.kind.value,
                "default": to_json(default),
                "tip": _tooltip(spec, prefix, default),
            }
            if spec.choices is not None:
                c["choices"] = [m.name.lower() for m in spec.choices]
            if spec.widget is Widget.LENGTH:
                c["min"], c["max"] = (diagonal * s for s in LENGTH_SPAN)
                c["start"] = settings.band(prefix).reach(diagonal) if prefix else None
            elif spec.widget in (Widget.SLIDER, Widget.LOG_SLIDER, Widget.STRENGTH):
                c["min"], c["max"] = _slider_range(spec)
                # A logarithmic slider cannot reach 0: its first position stands for it.
                c["zero"] = spec.widget is Widget.LOG_SLIDER and spec.lo == 0 and not spec.lo_open
            out.append(c)
    return out


def _slider_range(spec: SettingSpec) -> tuple[float, float]:
    """A slider's ends: the range's, an open end moved in by a thousandth of the span (or to a
    thousandth of the top on a logarithmic slider, whose bottom cannot be 0)."""
    lo = 0.0 if spec.lo is None else float(spec.lo)
    hi = float(spec.hi)
    if spec.widget is Widget.LOG_SLIDER and lo <= 0:
        lo = hi * 1e-3
    elif spec.lo_open:
        lo += (hi - lo) * 1e-3
    if spec.hi_open:
        hi -= (hi - lo) * 1e-3
    return lo, hi


def values(settings: SSOSettings) -> dict[str, Any]:
    """Every setting's current value as JSON, by key."""
    out = {}
    for prefix, group in _groups():
        holder = settings.band(prefix) if prefix else settings
        for spec in group:
            out[setting_key(prefix, spec.name)] = to_json(getattr(holder, spec.name))
    return out


def unused(settings: SSOSettings) -> list[str]:
    """The keys of the settings that ``settings``' methods do not read, or that another
    setting overrides (``dmax`` while ``dmax_abs`` is set): the panel greys them out."""
    out = []
    for prefix, group in _groups():
        holder = settings.band(prefix) if prefix else settings
        read = {s.name for s in knobs(settings, prefix or None)}
        for spec in group:
            over = spec.overridden_by and getattr(holder, spec.overridden_by) is not None
            if spec.name not in read or over:
                out.append(setting_key(prefix, spec.name))
    return out


def apply(settings: SSOSettings, key: str, value: Any) -> SSOSettings:
    """``settings`` with the setting ``key`` (``low.dmax``, ``transfer``) set to ``value`` as the
    browser sends it (JSON); validated, so a value out of range raises :class:`SettingsError`
    naming the setting."""
    prefix, _, name = key.rpartition(".")
    group = dict(_groups()).get(prefix, ())
    spec = next((s for s in group if s.name == name), None)
    if spec is None:
        raise SettingsError(f"no setting named '{key}'", "use a key the viewer's controls list")
    change = {name: _from_json(spec, value)}
    try:
        new = settings.replace_band(prefix, **change) if prefix else settings.replace(**change)
        return new.validate()
    except SettingsError as exc:  # named by its key, as the caller and the controls name it
        raise exc.worded(lambda k: k) from None


def _from_json(spec: SettingSpec, value: Any) -> Any:
    """A JSON value in the Python type the setting's kind takes (a count from 12.0 is 12; a
    choice stays its name, which the settings read)."""
    if value is None:
        return None
    if spec.kind is Kind.COUNT and isinstance(value, float) and value.is_integer():
        return int(value)
    if spec.kind in (Kind.COLOUR, Kind.DIRECTION) and isinstance(value, list):
        return tuple(value)
    return value
