"""What the quality benchmarks share: their scenes and cameras, argument types, settings helpers,
the interleaved timing of a scene's configurations and the report's number formats and tables.

quality.py, quality_temporal.py, estimators.py and bounds.py import this module and not each
other (quality.py alone imports quality_temporal.py, for its section). The scripts run as
``python benchmarks/NAME.py``, so this folder is on ``sys.path``.
"""

from __future__ import annotations

import argparse
import datetime
import math
import statistics
import tempfile
from collections.abc import Sequence
from pathlib import Path

from _provenance import MODELS as MODELS_DIR

from obscurances import Camera, Renderer, SSOSettings
from obscurances.api import frame_camera
from obscurances.loaders import load_scene
from obscurances.settings import BANDS
from obscurances.timing import interleaved_laps

ROOT = Path(__file__).resolve().parents[1]

# ---------------------------------------------------------------------------------- scenes
BUILTIN = ("default", "wall", "city", "cornell")
# Traced references, kept between runs of estimators.py and voxels.py (keyed by their inputs).
REFERENCE_CACHE = Path(tempfile.gettempdir()) / "obscurances-references"
# Model scenes: (path under the models folder, camera or None for auto-framing). The closed
# interiors get a camera inside (auto-framing would see the roof): Sponza's is the README's.
MODELS: dict[str, tuple[str, Camera | None]] = {
    "sponza": ("crytek-sponza/sponza.glb", Camera((1150, 180, -60), (-800, 420, 60), fov=60)),
    "sibenik": ("sibenik/sibenik.glb", Camera((-18, -10, 0), (10, -9, 0), fov=60)),
    "breakfast-room": ("breakfast-room/breakfast-room.glb", Camera((0, 2, 9), (0, 1.5, 0), fov=60)),
    "cornell-box": ("cornell-box/CornellBox-Original.obj", None),
    "bunny": ("stanford-bunny/bun_zipper.ply", None),
}


def found_scenes(models: Path) -> tuple[str, ...]:
    """The built-in scenes and the model scenes whose file is under ``models``."""
    return BUILTIN + tuple(m for m, (f, _) in MODELS.items() if (models / f).is_file())


def load(name: str, models: Path, size: tuple[int, int]):
    """Scene ``name`` (built-in or of :data:`MODELS`) and its camera, clipped to its bounds."""
    if name in MODELS:
        rel, camera = MODELS[name]
        path = models / rel
        if not path.is_file():
            raise SystemExit(
                f"model '{name}' not found at {path} (see --models or $OBSCURANCES_MODELS)"
            )
        scene = load_scene(str(path))
    else:
        scene, camera = load_scene(name), None
    camera = (camera or frame_camera(scene, size)).with_clip_planes(scene.bounds)
    return scene, camera


# ---------------------------------------------------------------------------------- arguments
def size(text: str) -> tuple[int, int]:
    """WxH."""
    w, h = (int(p) for p in text.lower().split("x"))
    return w, h


def ints(text: str) -> tuple[int, ...]:
    return tuple(int(p) for p in text.split(",") if p)


def floats(text: str) -> tuple[float, ...]:
    return tuple(float(p) for p in text.split(",") if p)


def words(text: str) -> tuple[str, ...]:
    return tuple(p.strip() for p in text.split(",") if p.strip())


def add_models_argument(p: argparse.ArgumentParser) -> None:
    """``--models``: the shared models folder, ``../shared/models`` beside the repository or
    $OBSCURANCES_MODELS."""
    p.add_argument("--models", type=Path, default=MODELS_DIR, help="shared models folder")


# ---------------------------------------------------------------------------------- settings
CONVERGED_SAMPLES = 256
# Targets the report checks (the project's issues 4 and 6).
MULTIRES_MAX_LOSS = 0.10  # multi-resolution may lose at most 10 % MAE against full size
FILTER_MIN_GAIN = 0.30  # filtering: at least 30 % lower MAE at equal frame time, and higher SSIM


def paper_centre() -> SSOSettings:
    """The paper estimator's centre of the quality report: the package's default until the
    horizon estimator replaced it (commit f9b8da4): ``--preset paper`` with the bands at 1/4,
    1/2 and 1 of the size and filtered at radii 3, 2 and 0. benchmarks/estimators.py sets the
    horizon default against it."""
    s = SSOSettings.preset("paper")
    for b, (k, r) in zip(BANDS, ((4, 3), (2, 2), (1, 0)), strict=True):
        s = s.replace_band(b, resolution=k, filter_radius=r)
    return s


def describe(s: SSOSettings) -> dict:
    """The knobs the quality report varies (and the reaches, as context), as plain JSON."""
    return {
        "estimator": s.estimator.name.lower(),
        "combine": s.combine.name.lower(),
        "pattern": s.pattern.name.lower(),
        "seed": s.seed,
        "bands": {
            b: {
                "angle": s.band(b).angle,
                "samples": s.band(b).samples,
                "resolution": s.band(b).resolution,
                "filter_radius": s.band(b).filter_radius,
                "dmax": s.band(b).dmax,
                "enabled": s.band(b).enabled,
            }
            for b in BANDS
        },
    }


def all_bands(s: SSOSettings, **changes) -> SSOSettings:
    """``s`` with ``changes`` applied to every band."""
    for b in BANDS:
        s = s.replace_band(b, **changes)
    return s


# ---------------------------------------------------------------------------------- timing
BAND_PASSES = (*BANDS, *(f"{b}_filter" for b in BANDS))


def time_configs(
    renderer: Renderer, camera, size: tuple[int, int], runs: Sequence[tuple], rounds, frames
) -> None:
    """Time each ``(settings, run record)`` of ``runs`` interleaved
    (:func:`obscurances.timing.interleaved_laps`) and write into each record its medians over
    all rounds: ``frame_ms`` (the passes' sum), ``band_ms`` (the band and filter passes, the part
    the knobs change), ``pass_ms``, the ``*_min`` twins (the fastest frame's: on a shared machine
    other load only adds time) and ``frame_ms_all``."""
    laps = interleaved_laps(renderer, camera, [s for s, _ in runs], size, rounds, frames)
    for (_, r), frames_laps in zip(runs, laps, strict=True):
        totals = [sum(t.values()) for t in frames_laps]
        bands = [sum(t.get(k, 0.0) for k in BAND_PASSES) for t in frames_laps]
        passes: dict[str, list[float]] = {}
        for t in frames_laps:
            for k, v in t.items():
                passes.setdefault(k, []).append(v)
        r["frame_ms"] = statistics.median(totals)
        r["band_ms"] = statistics.median(bands)
        r["band_ms_min"] = min(bands)
        r["frame_ms_min"] = min(totals)
        r["pass_ms_min"] = {k: min(v) for k, v in passes.items()}
        r["frame_ms_all"] = totals
        r["pass_ms"] = {k: statistics.median(v) for k, v in passes.items()}


# ---------------------------------------------------------------------------------- report
_LOG: Path | None = None


def log_to(path: Path | None) -> None:
    """Also append :func:`log`'s lines to ``path`` (None: the terminal only)."""
    global _LOG
    _LOG = path


def log(text: str) -> None:
    """A progress line with the time of day, on stdout (and the :func:`log_to` file)."""
    stamp = datetime.datetime.now().strftime("%H:%M:%S")
    print(f"{stamp} {text}", flush=True)
    if _LOG is not None:
        with _LOG.open("a") as f:
            f.write(f"{stamp} {text}\n")


def fmt(x, digits=4) -> str:
    """A number with ``digits`` decimals, "–" for a missing one."""
    return "–" if x is None else f"{x:.{digits}f}"


def pct(x) -> str:
    """A ratio less one as a signed percentage, "–" for a missing one."""
    return "–" if x is None else f"{x * 100:+.1f} %"


def ms_text(run) -> str:
    """A run's median frame time, "–" for an untimed one."""
    return "–" if run is None or "frame_ms" not in run else f"{run['frame_ms']:.1f}"


def geomean(xs) -> float | None:
    """The geometric mean of the positive numbers of ``xs`` (None where there are none)."""
    xs = [x for x in xs if x is not None and x > 0]
    return math.exp(sum(math.log(x) for x in xs) / len(xs)) if xs else None


def md_table(header: list[str], rows: list[list[str]], align: str | None = None) -> list[str]:
    """A Markdown table; ``align`` one letter per column, "l" or "r" (default: the first left,
    the others right)."""
    align = align or "l" + "r" * (len(header) - 1)
    sep = ["---:" if a == "r" else "---" for a in align]
    return [
        "| " + " | ".join(header) + " |",
        "| " + " | ".join(sep) + " |",
        *("| " + " | ".join(r) + " |" for r in rows),
    ]
