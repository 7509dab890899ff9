"""The dataset manifest: a TOML file naming models, views, sizes, settings and what to keep.

:func:`load_manifest` reads and validates it; every mistake is a :class:`ManifestError` of one
line that names the field (``models[1].frames``) and the fix. docs/dataset.md lists the fields.
Relative model and settings paths are relative to the manifest's folder.
"""

from __future__ import annotations

import glob as globlib
import math
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from .. import builtin
from ..errors import ObscuranceError
from ..parsing import parse_size
from ..settings import SSOSettings
from ..settings_io import load_settings, read_toml

#: What a sample can hold: groups of array names (docs/dataset.md, "Sample layout").
GROUPS: dict[str, tuple[str, ...]] = {
    "gbuffer": ("position", "normal", "albedo", "mask"),
    "sso": (
        *(f"{b}{s}" for s in ("", "_rgb") for b in ("low", "mid", "high")),
        "obscurance",
        "obscurance_rgb",
        "final",
    ),
}
GROUPS["reference"] = tuple(f"ref_{n}" for n in GROUPS["sso"])
GROUPS["heightfield"] = tuple(f"hf_{n}" for n in GROUPS["sso"])
#: Every array name, in the order a sample file stores them; ``view`` and ``projection`` (the
#: camera's 4x4 matrices) are in every sample.
ARRAY_NAMES: tuple[str, ...] = (*(n for g in GROUPS.values() for n in g), "view", "projection")
DEFAULT_HOLDS = ("gbuffer", "sso", "reference")

VIEW_KINDS = ("framed", "camera", "orbit", "inside", "around")
_TOP_KEYS = {"spp", "seed", "chunk", "sizes", "holds", "models", "views", "settings"}
_MODEL_KEYS = {"builtin", "path", "glob", "animation", "frames", "name"}
_VIEW_KEYS: dict[str, dict[str, Any]] = {
    # kind: {key: default}; "count" views per entry (a given camera is one view)
    "framed": {"fov": 45.0},
    "camera": {"eye": None, "target": None, "up": [0.0, 1.0, 0.0], "fov": 45.0},
    "orbit": {"count": 8, "elevation": 20.0, "distance": 1.0, "start": 0.0, "fov": 45.0},
    "inside": {"count": 4, "seed": 0, "margin": 0.1, "fov": 60.0},
    "around": {
        "count": 4,
        "seed": 0,
        "distance": [0.8, 1.4],
        "elevation": [5.0, 60.0],
        "jitter": 0.1,
        "fov": 45.0,
    },
}


class ManifestError(ObscuranceError):
    """A manifest that cannot be read or holds an invalid field."""


@dataclass(frozen=True)
class ModelSpec:
    """One model of the manifest: a built-in scene or a model file, maybe animated.

    ``frames``: None for a still model; else a tuple of ``{"t": seconds}`` or
    ``{"index": k, "of": n}`` (frame k of n spread over the animation's period).
    """

    name: str
    builtin: str | None = None
    path: str | None = None
    frames: tuple[dict, ...] | None = None

    @property
    def source(self) -> str:
        return self.builtin if self.builtin is not None else str(self.path)


@dataclass(frozen=True)
class Manifest:
    path: Path
    models: tuple[ModelSpec, ...]
    views: tuple[dict, ...]
    sizes: tuple[tuple[int, int], ...]
    settings: dict[str, SSOSettings]
    holds: tuple[str, ...]
    spp: int = 64
    seed: int = 0
    chunk: int = 8
    settings_sources: dict[str, str] = field(default_factory=dict)


def load_manifest(path: str | os.PathLike) -> Manifest:
    """Read and validate a manifest file (see docs/dataset.md for its fields)."""
    p = Path(path)
    data = read_toml(p, "manifest", ManifestError, "check the path")
    return parse_manifest(data, p)


def parse_manifest(data: dict[str, Any], path: Path) -> Manifest:
    """Validate the manifest's TOML table ``data`` (read from ``path``)."""

    def fail(where: str, problem: str, fix: str) -> None:
        raise ManifestError(f"manifest '{path}': {where}: {problem}", fix)

    _unknown(data, _TOP_KEYS, "", fail)
    base = path.parent
    spp = _whole(data.get("spp", 64), "spp", 1, fail)
    seed = _whole(data.get("seed", 0), "seed", 0, fail)
    chunk = _whole(data.get("chunk", 8), "chunk", 1, fail)
    sizes = tuple(_size(s, f"sizes[{i}]", fail) for i, s in enumerate(_list(data, "sizes", fail)))
    if "sizes" not in data:
        sizes = ((320, 240),)
    holds = _holds(data.get("holds", list(DEFAULT_HOLDS)), fail)
    if "models" not in data:
        fail("models", "missing", "add at least one [[models]] table (builtin, path or glob)")
    models = []
    for i, entry in enumerate(_list(data, "models", fail)):
        models.extend(_models(entry, f"models[{i}]", base, fail))
    if not models:
        fail("models", "is empty", "add at least one [[models]] table (builtin, path or glob)")
    views: list[dict] = []
    for i, entry in enumerate(_list(data, "views", fail) if "views" in data else [{}]):
        views.extend(_views(entry, i, fail))
    settings, sources = _settings(data.get("settings", {"default": {}}), base, fail)
    return Manifest(
        path=path,
        models=tuple(models),
        views=tuple(views),
        sizes=sizes,
        settings=settings,
        holds=holds,
        spp=spp,
        seed=seed,
        chunk=chunk,
        settings_sources=sources,
    )


# ----------------------------------------------------------------------------------------------
def _unknown(table: dict, known: set, where: str, fail) -> None:
    for key in table:
        if key not in known:
            fail(
                f"{where}{key}",
                "is not a known field",
                f"use one of {', '.join(sorted(known))} (docs/dataset.md)",
            )


def _list(data: dict, key: str, fail) -> list:
    value = data.get(key, [])
    if not isinstance(value, list):
        fail(key, f"must be an array, not {type(value).__name__}", f"write it as {key} = [...]")
    return value


def _whole(value: Any, where: str, lo: int, fail) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or value < lo:
        fail(where, f"{value!r} is not a whole number >= {lo}", f"give {where} = {max(lo, 1)}")
    return int(value)


def _number(value: Any, where: str, fail, lo: float = -math.inf, hi: float = math.inf) -> float:
    ok = isinstance(value, (int, float)) and not isinstance(value, bool)
    if not ok or not (lo <= value <= hi) or not math.isfinite(value):
        rng = f" in [{lo:g}, {hi:g}]" if math.isfinite(lo) or math.isfinite(hi) else ""
        fail(where, f"{value!r} is not a finite number{rng}", "fix the value")
    return float(value)


def _vector(value: Any, where: str, fail) -> list[float]:
    if not isinstance(value, list) or len(value) != 3:
        fail(
            where,
            f"{value!r} is not three numbers",
            f"write it as {where.split('.')[-1]} = [x, y, z]",
        )
    return [_number(v, where, fail) for v in value]


def _size(value: Any, where: str, fail) -> tuple[int, int]:
    try:
        if isinstance(value, str):
            w, h = parse_size(value)  # a ValueError (ValueTextError) for anything else
        elif isinstance(value, list) and all(type(v) is int for v in value):
            w, h = value
        else:
            raise ValueError
    except ValueError:
        fail(where, f"{value!r} is not a size", 'write it as "64x48" or [64, 48]')
    if w < 1 or h < 1:
        fail(where, f"{w}x{h} is smaller than 1x1", "give a width and height of at least 1")
    return int(w), int(h)


def _holds(value: Any, fail) -> tuple[str, ...]:
    if not isinstance(value, list) or not value or not all(isinstance(v, str) for v in value):
        fail("holds", f"{value!r} is not a non-empty array of names", 'e.g. holds = ["gbuffer"]')
    names = set()
    for i, v in enumerate(value):
        if v in GROUPS:
            names.update(GROUPS[v])
        elif v in ARRAY_NAMES and v not in ("view", "projection"):
            names.add(v)
        else:
            fail(
                f"holds[{i}]",
                f"'{v}' is not a group or an array name",
                f"use {', '.join(GROUPS)} or an array name from docs/dataset.md",
            )
    return tuple(n for n in ARRAY_NAMES if n in names or n in ("view", "projection"))


def _models(entry: Any, where: str, base: Path, fail) -> list[ModelSpec]:
    if not isinstance(entry, dict):
        fail(where, "must be a table", "write it as [[models]] with builtin, path or glob")
    _unknown(entry, _MODEL_KEYS, f"{where}.", fail)
    given = [k for k in ("builtin", "path", "glob", "animation") if k in entry]
    if len(given) != 1:
        fail(
            where,
            f"has {' and '.join(given) or 'none'} of builtin/path/glob/animation",
            "give exactly one of them",
        )
    kind = given[0]
    value = entry[kind]
    if not isinstance(value, str) or not value:
        fail(f"{where}.{kind}", f"{value!r} is not a non-empty string", "give a name or path")
    frames = None
    if kind == "animation":
        frames = _frames(entry.get("frames", 8), f"{where}.frames", fail)
    elif "frames" in entry:
        fail(f"{where}.frames", "applies to animations only", "use animation = ... with frames")
    name = entry.get("name")
    if name is not None and not isinstance(name, str):
        fail(f"{where}.name", f"{name!r} is not a string", "give a label")
    if kind == "glob":
        matches = sorted(globlib.glob(str(base / value), recursive=True))
        if not matches:
            fail(
                f"{where}.glob",
                f"'{value}' matches no file (relative to {base})",
                "check the pattern",
            )
        return [ModelSpec(name=Path(m).name, path=str(Path(m).resolve())) for m in matches]
    builtin_name = value.partition(":")[0]
    if kind == "builtin" or (kind == "animation" and builtin_name in builtin.SCENES):
        if builtin_name not in builtin.SCENES:
            fail(
                f"{where}.builtin",
                f"'{value}' is not a built-in scene",
                f"use one of {', '.join(builtin.names())}",
            )
        return [ModelSpec(name=name or value, builtin=value, frames=frames)]
    full = Path(value) if Path(value).is_absolute() else base / value
    # A missing file is not a manifest error: its samples are marked failed and the rest go on.
    return [ModelSpec(name=name or Path(value).name, path=str(full.resolve()), frames=frames)]


def _frames(value: Any, where: str, fail) -> tuple[dict, ...]:
    if isinstance(value, int) and not isinstance(value, bool) and value >= 1:
        return tuple({"index": k, "of": value} for k in range(value))
    if isinstance(value, list) and value:
        return tuple({"t": _number(t, f"{where}[{i}]", fail, 0.0)} for i, t in enumerate(value))
    fail(
        where,
        f"{value!r} is neither a frame count nor a list of times",
        "give frames = 8 (spread over one period) or frames = [0.0, 0.5] (seconds)",
    )
    return ()


def _views(entry: Any, i: int, fail) -> list[dict]:
    where = f"views[{i}]"
    if not isinstance(entry, dict):
        fail(where, "must be a table", "write it as [[views]] with kind = ...")
    kind = entry.get("kind", "framed")
    if kind not in VIEW_KINDS:
        fail(
            f"{where}.kind",
            f"{kind!r} is not a kind of view",
            f"use one of {', '.join(VIEW_KINDS)}",
        )
    defaults = _VIEW_KEYS[kind]
    _unknown(entry, {"kind", *defaults}, f"{where}.", fail)
    spec: dict[str, Any] = {"kind": kind}
    for key, default in defaults.items():
        value = entry.get(key, default)
        at = f"{where}.{key}"
        if value is None:
            fail(at, "missing", f"a '{kind}' view needs {key} = [x, y, z]")
        if key in ("eye", "target", "up"):
            value = _vector(value, at, fail)
        elif key in ("count", "seed"):
            value = _whole(value, at, 1 if key == "count" else 0, fail)
        elif key == "fov":
            value = _number(value, at, fail, 1e-3, 179.0)
        elif isinstance(default, list):  # [lo, hi] ranges
            if not isinstance(value, list) or len(value) != 2:
                fail(at, f"{value!r} is not [low, high]", f"write it as {key} = {default}")
            value = [_number(v, at, fail) for v in value]
            if value[0] > value[1]:
                fail(at, f"low {value[0]:g} is above high {value[1]:g}", "swap them")
        elif key == "margin":
            value = _number(value, at, fail, 0.0, 0.49)
        elif key in ("distance", "jitter"):
            value = _number(value, at, fail, 0.0)
        else:
            value = _number(value, at, fail)
        spec[key] = value
    if kind == "camera" and spec["eye"] == spec["target"]:
        fail(f"{where}.eye", "is the same point as target", "put the camera elsewhere")
    # An orbit's azimuths depend on its count; a random view's camera does not (view k is the
    # same whatever the count), so raising a count keeps the views already made.
    count = spec.pop("count", 1)
    if kind == "orbit":
        spec["of"] = count
    return [{**spec, "entry": i, "index": k} for k in range(count)]


def _settings(value: Any, base: Path, fail) -> tuple[dict[str, SSOSettings], dict[str, str]]:
    if not isinstance(value, dict) or not value:
        fail(
            "settings",
            "must be a table of named variants",
            'write [settings] with e.g. default = {} or mine = "my.toml"',
        )
    out, sources = {}, {}
    for name, v in value.items():
        where = f"settings.{name}"
        try:
            if isinstance(v, str):
                full = Path(v) if Path(v).is_absolute() else base / v
                out[name], sources[name] = load_settings(full), str(full)
            elif isinstance(v, dict):
                out[name], sources[name] = SSOSettings.from_dict(v).validate(), "inline"
            else:
                fail(
                    where,
                    f"{v!r} is neither a table nor a file name",
                    "give an inline table or the path of a settings TOML file",
                )
        except ObscuranceError as exc:
            if isinstance(exc, ManifestError):
                raise
            fail(where, exc.problem, exc.fix or "fix the setting")
        except (TypeError, ValueError) as exc:
            fail(where, str(exc), "check the setting's type (docs/dataset.md)")
    return out, sources
