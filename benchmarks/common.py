"""What the quality benchmarks share: their scenes and cameras, argument types, settings helpers,
the interleaved timing of a scene's configurations and the report's number formats and tables.

quality.py, quality_temporal.py, estimators.py and bounds.py import this module and not each
other (quality.py alone imports quality_temporal.py, for its section). The scripts run as
``python benchmarks/NAME.py``, so this folder is on ``sys.path``.
"""

from __future__ import annotations

import argparse
import datetime
import os
import platform
import tempfile
from collections.abc import Sequence
from pathlib import Path

from toolkit import CAMERAS, ROOT, View, git_state, interleaved, loadavg, shown_command
from toolkit import MODELS as MODELS_DIR

from obscurances import Renderer, SSOSettings
from obscurances.api import frame_camera
from obscurances.loaders import load_scene
from obscurances.parsing import parse_size as size  # --size WxH, the one parser
from obscurances.settings import BANDS

__all__ = ["MODELS_DIR", "ROOT"]  # and the names below; the report machinery is in toolkit.py


# ---------------------------------------------------------------------------------- records
def record_head(renderer: Renderer | None = None) -> dict:
    """The head of a quality record (quality.py, quality_temporal.py, bounds.py), as their
    reports print it: the command, the date to the minute, the machine in one line, the git
    state, the load at the start and, with ``renderer``, its GL_RENDERER."""
    head = {
        "command": shown_command(),
        "date": datetime.datetime.now().isoformat(timespec="minutes"),
        "machine": f"{platform.machine()}, {os.cpu_count()} CPUs, "
        f"Python {platform.python_version()}",
        "git": git_state(),
        "loadavg_start": loadavg(),
    }
    return head if renderer is None else {**head, "gl_renderer": renderer.ctx.info["GL_RENDERER"]}


# ---------------------------------------------------------------------------------- scenes
BUILTIN = ("default", "wall", "city", "cornell")
# Traced references, kept between runs of estimators.py and voxels.py (keyed by their inputs).
REFERENCE_CACHE = Path(tempfile.gettempdir()) / "obscurances-references"
# Model scenes: (path under the models folder, camera of toolkit.CAMERAS or None for
# auto-framing).
MODELS: dict[str, tuple[str, View | None]] = {
    "sponza": ("crytek-sponza/sponza.glb", CAMERAS["sponza"]),
    "sibenik": ("sibenik/sibenik.glb", CAMERAS["sibenik"]),
    "breakfast-room": ("breakfast-room/breakfast-room.glb", CAMERAS["breakfast-room"]),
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
        if camera is not None:
            return scene, camera.camera(scene.bounds)
    else:
        scene = load_scene(name)
    return scene, frame_camera(scene, size).with_clip_planes(scene.bounds)


# ---------------------------------------------------------------------------------- arguments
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


# What the full run and ``--quick`` give the flags :func:`add_run_arguments` adds, when left out.
FULL = {"size": (400, 300), "spp": 256, "rounds": 3, "frames": 2}
QUICK = {"size": (200, 150), "spp": 64, "rounds": 1, "frames": 1}


def add_run_arguments(p: argparse.ArgumentParser, scenes: str) -> None:
    """The flags quality.py and quality_temporal.py share: the scenes (``scenes`` their help),
    size, models, reference rays, timing rounds and frames, tracing threads and ``--quick``."""
    p.add_argument("--size", type=size, default=None, help="WxH; default 400x300 (quick 200x150)")
    p.add_argument("--scenes", type=words, default=None, help=scenes)
    add_models_argument(p)
    p.add_argument("--spp", type=int, default=None, help="reference rays per pixel; default 256")
    p.add_argument("--rounds", type=int, default=None, help="timing rounds; default 3")
    p.add_argument("--frames", type=int, default=None, help="timed frames per round; default 2")
    p.add_argument("--threads", type=int, default=2, help="tracing threads; default 2")


def run_defaults(a: argparse.Namespace, full: dict, quick: dict) -> argparse.Namespace:
    """The flags left out set to the full run's defaults (:data:`FULL` and ``full``) or, with
    ``--quick``, to its (:data:`QUICK` and ``quick``); the scenes: all found."""
    for key, value in ({**QUICK, **quick} if a.quick else {**FULL, **full}).items():
        if getattr(a, key) is None:
            setattr(a, key, value)
    if a.scenes is None:
        a.scenes = found_scenes(a.models)
    return a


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
    """Time each ``(settings, run record)`` of ``runs`` interleaved (:func:`toolkit.interleaved`)
    and write its timings into each record, with ``band_ms`` (and ``band_ms_min``): the band and
    filter passes' sum, the part the knobs change."""
    configs = [s for s, _ in runs]
    timed = interleaved(renderer, camera, configs, size, rounds, frames, {"band_ms": BAND_PASSES})
    for (_, r), t in zip(runs, timed, strict=True):
        r.update(t)


def ms_text(run) -> str:
    """A run's median frame time, "–" for an untimed one."""
    return "–" if run is None or "frame_ms" not in run else f"{run['frame_ms']:.1f}"
