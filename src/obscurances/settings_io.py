"""Settings files: :class:`~obscurances.settings.SSOSettings` as TOML.

A settings file is the TOML form of :meth:`SSOSettings.to_dict`: the method and lighting
settings as top-level keys, each band as a table (``[low]``, ``[mid]``, ``[high]``). Every key is
optional (a missing one keeps its default) and every key is written with a comment giving its
meaning, unit, range and default, so a saved file doubles as documentation::

    transfer = "sqrt"
    bleeding = 1.0

    [low]
    angle = 50.0
    dmax = 0.25

Reading uses the standard library's ``tomllib`` (``tomli`` on Python 3.10). Writing uses the tiny
serializer below (flat tables of numbers, strings, booleans and arrays are all a settings file
holds), so the package needs no TOML writer. ``dmax_abs = None`` (relative reach) is written as
an absent key, since TOML has no null.

Any problem with a file is a :class:`~obscurances.errors.SettingsError` that names the file.
"""

from __future__ import annotations

import json
import math
import os
from pathlib import Path
from typing import Any

from .errors import ObscuranceError, SettingsError
from .settings import BANDS, SSOSettings
from .settings.fields import Kind, specs

try:  # Python >= 3.11
    import tomllib
except ModuleNotFoundError:  # pragma: no cover - Python 3.10
    import tomli as tomllib  # type: ignore[no-redef]

__all__ = ["dumps_toml", "load_settings", "read_toml", "save_settings"]

HEADER = (
    "# obscurances settings (SSOSettings), read by 'obscurances render --settings FILE' and\n"
    "# the viewer's Load button. Every key is optional: a missing key keeps its default.\n"
)


# ----------------------------------------------------------------------------------------------
# Writing
# ----------------------------------------------------------------------------------------------
def _value(v: Any, where: str) -> str:
    """One TOML value: bool, int, float, string or a flat array of those."""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if math.isnan(v):
            return "nan"
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return repr(v)  # shortest round-trip form: '0.05', '1e-05', '60.0' are all TOML floats
    if isinstance(v, str):
        return json.dumps(v)  # JSON escapes (\", \\, \n, \uXXXX) are valid TOML basic strings
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_value(x, where) for x in v) + "]"
    raise TypeError(f"cannot write {type(v).__name__} value of '{where}' as TOML")


def _key(k: str) -> str:
    bare = k and all(c.isalnum() or c in "-_" for c in k) and k.isascii()
    return k if bare else json.dumps(k)


def dumps_toml(data: dict[str, Any], comments: dict[str, str] | None = None) -> str:
    """A flat TOML document: scalar and array keys first, then one table per dict value.

    ``comments`` maps ``key`` or ``table.key`` to a comment line written above it; ``None``
    values are left out (TOML has no null). Nested tables deeper than one level are refused.
    """
    comments = comments or {}
    lines: list[str] = []

    def put(prefix: str, items: dict[str, Any]) -> None:
        for k, v in items.items():
            if v is None or isinstance(v, dict):
                continue
            where = f"{prefix}{k}"
            if where in comments:
                lines.append(f"# {comments[where]}")
            lines.append(f"{_key(k)} = {_value(v, where)}")

    put("", data)
    for k, v in data.items():
        if isinstance(v, dict):
            if any(isinstance(x, dict) for x in v.values()):
                raise TypeError(f"table '{k}' is nested deeper than one level")
            lines.append("")
            lines.append(f"[{_key(k)}]")
            put(f"{k}.", v)
    return "\n".join(lines) + "\n"


def _comments(settings: SSOSettings) -> dict[str, str]:
    """Each key's comment: its declaration's description (help, unit, range, default)."""
    defaults = type(settings)()
    out = {spec.name: spec.describe(getattr(defaults, spec.name)) for spec in specs(defaults)}
    for band in BANDS:
        b = defaults.band(band)
        for spec in specs(b):
            out[f"{band}.{spec.name}"] = spec.describe(getattr(b, spec.name))
    return out


def save_settings(settings: SSOSettings, path: str | os.PathLike) -> Path:
    """Write ``settings`` (validated first) to ``path`` as TOML; returns the path.

    Raises :class:`SettingsError` for invalid settings or a file that cannot be written.
    """
    p = Path(path)
    settings.validate()
    text = HEADER + "\n" + dumps_toml(settings.to_dict(), _comments(settings))
    try:
        if p.parent != Path(""):
            p.parent.mkdir(parents=True, exist_ok=True)
        tmp = p.with_name(f".{p.name}.tmp")
        tmp.write_text(text, encoding="utf-8")
        os.replace(tmp, p)
    except OSError as exc:
        raise SettingsError(
            f"cannot write settings file '{p}' ({exc.strerror or exc})", "choose a writable path"
        ) from None
    return p


# ----------------------------------------------------------------------------------------------
# Reading
# ----------------------------------------------------------------------------------------------
def _numbers(value: Any, n: int) -> bool:
    return (
        isinstance(value, list)
        and len(value) == n
        and all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in value)
    )


def _whole(value: Any) -> bool:
    return isinstance(value, int) and not isinstance(value, bool)


def _real(value: Any) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


_VECTOR = (lambda v: _numbers(v, 3), "an array of 3 numbers", lambda v: [float(x) for x in v])

# Per kind of setting: whether a TOML value is of that kind, what it should have been, and the
# value as the settings take it (ints are accepted for numbers and become floats).
_TOML_KINDS = {
    Kind.SWITCH: (lambda v: isinstance(v, bool), "true or false", lambda v: v),
    Kind.COUNT: (_whole, "a whole number", lambda v: v),
    Kind.NUMBER: (_real, "a number", float),
    Kind.CHOICE: (lambda v: isinstance(v, str), "a string", lambda v: v),
    Kind.COLOUR: _VECTOR,
    Kind.DIRECTION: _VECTOR,
}


def _coerce(defaults: Any, data: dict[str, Any], prefix: str, path: Path) -> dict[str, Any]:
    """Check TOML value types against the declared settings of ``defaults`` (an instance)."""
    out = dict(data)
    for spec in specs(defaults):
        if spec.name not in data:
            continue  # unknown keys are reported by from_dict; bands are checked on their own
        value = data[spec.name]
        ok, want, convert = _TOML_KINDS[spec.kind]
        if not ok(value):
            raise SettingsError(
                f"settings file '{path}': '{prefix}{spec.name}' = {value!r} is not {want}",
                "fix that key or delete it to use the default",
            )
        out[spec.name] = convert(value)
    return out


def read_toml(
    path: Path, noun: str, error: type[ObscuranceError], missing_fix: str
) -> dict[str, Any]:
    """The TOML file at ``path`` as a dict: the package's one TOML reader (settings files and
    dataset manifests), with one error ladder. Every way of failing (missing, a folder,
    unreadable, not TOML, not UTF-8, nested too deep for the parser) is one ``error`` naming the
    ``noun`` and the file; ``missing_fix`` is the fix for a missing one."""
    try:
        with open(path, "rb") as f:
            return tomllib.load(f)
    except FileNotFoundError:
        raise error(f"{noun} '{path}' does not exist", missing_fix) from None
    except IsADirectoryError:
        raise error(f"{noun} '{path}' is a directory", "pass a .toml file") from None
    except OSError as exc:
        raise error(
            f"cannot read {noun} '{path}' ({exc.strerror or exc})", "check its permissions"
        ) from None
    except tomllib.TOMLDecodeError as exc:
        raise error(
            f"{noun} '{path}' is not valid TOML ({exc})", "fix the syntax (see https://toml.io)"
        ) from None
    except UnicodeDecodeError:
        raise error(f"{noun} '{path}' is not UTF-8 text", "save it as UTF-8") from None
    except RecursionError:  # tomllib parses nested arrays and inline tables recursively
        raise error(
            f"{noun} '{path}' nests arrays or tables too deeply to read",
            "flatten them (no setting or manifest field nests more than a level or two)",
        ) from None


def load_settings(path: str | os.PathLike, base: SSOSettings | None = None) -> SSOSettings:
    """Read a TOML settings file written by :func:`save_settings` (or by hand); validated.
    Keys it leaves out keep their value in ``base`` (default: the defaults, or the file's own
    ``preset = "paper"``).

    Raises :class:`SettingsError` naming the file for a missing or unreadable file, invalid TOML,
    an unknown key, a value of the wrong type or a value outside its documented range.
    """
    p = Path(path)
    data = read_toml(
        p, "settings file", SettingsError, "check the path (the viewer's Save button writes one)"
    )
    try:
        defaults = type(base)() if base is not None else SSOSettings()
        data = _coerce(defaults, data, "", p)
        for band in BANDS:
            if band in data:
                if not isinstance(data[band], dict):
                    raise SettingsError(
                        f"settings file '{p}': '{band}' must be a table",
                        f"write it as a [{band}] section",
                    )
                data[band] = _coerce(defaults.band(band), data[band], f"{band}.", p)
        return type(defaults).from_dict(data, base).validate()
    except SettingsError as exc:
        if str(p) in exc.problem:
            raise
        exc = exc.worded(lambda key: key)  # in a file the setting is its key: low.angle
        raise SettingsError(f"settings file '{p}': {exc.problem}", exc.fix) from None
