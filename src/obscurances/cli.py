"""``obscurances`` command line: a thin shell over :mod:`obscurances.api`.

Every setting of :class:`~obscurances.settings.SSOSettings` has a flag, generated from the
dataclass fields (name, default, unit and range come from the field's metadata), so the help
text cannot disagree with the code. A user's mistake prints one line on stderr and exits 2.
"""

from __future__ import annotations

import argparse
import contextlib
import dataclasses
import json
import re
import statistics
import sys
import time
from collections.abc import Sequence

from . import __version__
from .errors import EXIT_USER_ERROR, ObscuranceError, SettingsError
from .settings import BANDS, BandSettings, SSOSettings, _range_text

DEFAULT_SCENE = "default"


class _Parser(argparse.ArgumentParser):
    """argparse that reports a usage error on one line and exits 2, like every other error.

    It also reads ``-800,420,60`` as a value rather than an unknown option, so that vectors with
    a negative first component need no ``=``.
    """

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        self._negative_number_matcher = re.compile(r"^-\d+$|^-\d*\.\d+$|^-[\d.]+(e[-+]?\d+)?,")

    def error(self, message: str) -> None:  # type: ignore[override]
        self.exit(EXIT_USER_ERROR, f"obscurances: error: {message} (see '{self.prog} --help')\n")


def _vec3(text: str) -> tuple[float, float, float]:
    try:
        parts = tuple(float(p) for p in text.split(","))
    except ValueError:
        parts = ()
    if len(parts) != 3:
        raise argparse.ArgumentTypeError(f"'{text}' is not X,Y,Z (three comma-separated numbers)")
    return parts  # type: ignore[return-value]


def _size(text: str) -> tuple[int, int]:
    try:
        w, h = (int(p) for p in text.lower().split("x"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"'{text}' is not WxH, e.g. 800x600") from None
    if w < 1 or h < 1:
        raise argparse.ArgumentTypeError(f"size {w}x{h} must be at least 1x1")
    return w, h


def _describe(meta: dict, default: object) -> str:
    unit = f" [{meta['unit']}]" if meta.get("unit") else ""
    rng = _range_text(meta) if "lo" in meta else ""
    rng = f", range {rng}" if rng else ""
    return f"{meta['help']}{unit}{rng}; default {default}".replace("%", "%%")


def add_settings_arguments(parser: argparse.ArgumentParser) -> None:
    """One flag per setting: ``--low-angle``, ``--transfer``, ``--no-bleeding`` …"""
    defaults = SSOSettings()
    for band in BANDS:
        group = parser.add_argument_group(f"{band}-frequency band")
        bdef = defaults.band(band)
        for f in dataclasses.fields(BandSettings):
            if f.name == "enabled":
                group.add_argument(
                    f"--no-{band}",
                    action="store_true",
                    help=f"disable the {band} band (it counts as fully open)",
                )
                continue
            kind = int if f.type == "int" else float  # counts: samples, resolution, filter_radius
            group.add_argument(
                f"--{band}-{f.name.replace('_', '-')}",
                dest=f"{band}__{f.name}",
                type=kind,
                default=None,
                metavar="N" if kind is int else "X",
                help=_describe(f.metadata, getattr(bdef, f.name)),
            )
    group = parser.add_argument_group("method and lighting")
    for f in dataclasses.fields(SSOSettings):
        if f.name in BANDS:
            continue
        flag = f"--{f.name.replace('_', '-')}"
        default = getattr(defaults, f.name)
        meta = f.metadata
        if "choices" in meta:
            group.add_argument(
                flag,
                choices=[m.name.lower() for m in meta["choices"]],
                default=None,
                help=f"{meta['help']}; default {default.name.lower()}",
            )
        elif "vector" in meta:
            group.add_argument(
                flag,
                type=_vec3,
                default=None,
                metavar="X,Y,Z",
                help=f"{meta['help']}; default {','.join(f'{v:g}' for v in default)}",
            )
        elif isinstance(default, bool):
            # --x / --no-x: a setting that is on (by default or in a settings file) can be
            # switched off on the command line too.
            group.add_argument(
                flag,
                action=argparse.BooleanOptionalAction,
                default=None,
                help=f"{meta['help']}; default {'on' if default else 'off'}",
            )
        elif isinstance(default, int):
            group.add_argument(
                flag,
                type=int,
                default=None,
                metavar="N",
                help=_describe(meta, default)
                if "lo" in meta
                else f"{meta['help']}; default {default}",
            )
        else:
            group.add_argument(
                flag, type=float, default=None, metavar="X", help=_describe(meta, default)
            )
    group.add_argument("--no-bleeding", action="store_true", help="grey obscurance (--bleeding 0)")
    group.add_argument("--no-direct", action="store_true", help="no direct light (--direct 0)")


def settings_from_args(
    args: argparse.Namespace, base: SSOSettings | None = None, sequence: bool = False
) -> SSOSettings:
    """The settings the flags ask for, on top of ``base`` (``--settings FILE``) or the defaults.

    ``sequence``: the command shows a sequence of frames (``view``, ``animate``, ``render
    --frames N`` with N > 1), where temporal accumulation is on unless ``--no-temporal`` or a
    settings file says otherwise: docs/quality.md ("Issue 6: temporal accumulation") measured
    it 15-31 times steadier and closer to the reference on most animated frames, while a single
    frame gains nothing from it (its first frame is the still image) and would pay its passes.
    """
    from_file = base is None and getattr(args, "settings", None)
    if from_file:
        from .settings_io import load_settings

        base = load_settings(args.settings)
    settings = base or SSOSettings()
    for band in BANDS:
        changes = {}
        for f in dataclasses.fields(BandSettings):
            value = (
                (False if getattr(args, f"no_{band}") else None)
                if f.name == "enabled"
                else getattr(args, f"{band}__{f.name}")
            )
            if value is not None:
                changes[f.name] = value
        if changes:
            settings = settings.replace_band(band, **changes)
    changes = {}
    for f in dataclasses.fields(SSOSettings):
        if f.name not in BANDS and getattr(args, f.name, None) is not None:
            changes[f.name] = getattr(args, f.name)
    if args.no_bleeding:
        changes["bleeding"] = 0.0
    if args.no_direct:
        changes["direct"] = 0.0
    if sequence and base is None and getattr(args, "temporal", None) is None:
        changes["temporal"] = True
    return settings.replace(**changes).validate()


def _add_scene_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "scene",
        nargs="?",
        default=DEFAULT_SCENE,
        metavar="SCENE_OR_MODEL",
        help="a built-in scene name ('obscurances scenes' lists them) or a model file "
        "(OBJ, PLY, glTF/GLB, STL, OFF); default %(default)s",
    )
    p.add_argument(
        "--size",
        type=_size,
        default=(800, 600),
        metavar="WxH",
        help="image size in pixels; default 800x600",
    )
    cam = p.add_argument_group("camera (default: framed from the bounding box)")
    cam.add_argument("--eye", type=_vec3, metavar="X,Y,Z", help="camera position, world units")
    cam.add_argument("--target", type=_vec3, metavar="X,Y,Z", help="point looked at, world units")
    cam.add_argument("--up", type=_vec3, metavar="X,Y,Z", help="up direction; default 0,1,0")
    p.add_argument(
        "--settings",
        metavar="FILE.toml",
        help="start from a settings file (as the viewer saves them); flags override it",
    )
    cam.add_argument(
        "--fov",
        type=float,
        default=45.0,
        help="vertical field of view, degrees, range (0, 180); default 45",
    )
    add_settings_arguments(p)


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(
        prog="obscurances",
        description="Screen Space Obscurances (Sunyer et al. "
        "2010): three-frequency image-space obscurances with colour bleeding.",
    )
    parser.add_argument("--version", action="version", version=f"%(prog)s {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)

    p = sub.add_parser("render", help="render a scene's maps, images and panel into a folder")
    _add_scene_arguments(p)
    p.add_argument("--out", default="out", metavar="DIR", help="output folder; default ./out")
    p.add_argument(
        "--frames",
        type=int,
        default=1,
        metavar="N",
        help="render the view N times in a row; from 2 on the frames accumulate (temporal "
        "accumulation, unless --no-temporal; the maps are the last, accumulated frame's); "
        "default 1",
    )

    p = sub.add_parser(
        "bench", help="time every pass over many frames (the scene counts as dynamic)"
    )
    _add_scene_arguments(p)
    p.add_argument("--frames", type=int, default=30, help="timed frames; default 30")
    p.add_argument(
        "--warmup",
        type=float,
        default=1.0,
        metavar="SECONDS",
        help="untimed rendering before timing, seconds; default 1",
    )
    p.add_argument(
        "--timer",
        choices=("auto", "wall", "gpu"),
        default="auto",
        help="per-pass times: wall clock with a finish after each pass, or GL timer queries "
        "(GPU time); auto: wall on a software rasteriser (llvmpipe, softpipe, SwiftShader), "
        "gpu otherwise; default auto",
    )
    p.add_argument("--json", action="store_true", help="print JSON only")

    sub.add_parser("scenes", help="list the built-in scenes")

    # These import their heavy dependencies (Embree, matplotlib, GLFW, ImGui) only when run.
    from .compare import add_compare_parser
    from .trace import add_reference_parser
    from .video import add_animate_parser
    from .viewer import add_view_parser

    add_reference_parser(sub)
    add_compare_parser(sub)
    add_view_parser(sub)
    add_animate_parser(sub)
    return parser


# ----------------------------------------------------------------------------------------------
def _prepare(args: argparse.Namespace, sequence: bool = False):
    from .api import frame_camera
    from .camera import Camera
    from .loaders import load_scene
    from .renderer import Renderer

    settings = settings_from_args(args, sequence=sequence)
    if not 0.0 < args.fov < 180.0:  # before frame_camera, which divides by sin(fov / 2); NaN too
        raise SettingsError(
            f"--fov = {args.fov:g} is outside (0, 180) degrees",
            "give a vertical field of view such as 45",
        )
    scene = load_scene(args.scene)
    camera = frame_camera(scene, args.size, args.fov)
    if args.eye or args.target or args.up:
        camera = Camera(
            args.eye or camera.eye, args.target or camera.target, args.up or camera.up, args.fov
        )
    camera = camera.with_clip_planes(scene.bounds)
    renderer = Renderer()
    renderer.check_size(args.size)
    renderer.set_scene(scene)
    return scene, camera, settings, renderer


def cmd_render(args: argparse.Namespace) -> int:
    from .output import write_outputs

    if args.frames < 1:
        raise SettingsError(f"--frames {args.frames} must be at least 1", "give a positive count")
    scene, camera, settings, renderer = _prepare(args, sequence=args.frames > 1)
    renderer.render(camera, settings, args.size)  # compiles the programs: not timed
    renderer.reset_history()
    renderer.accumulate(camera, settings, args.size, args.frames, timing=True)
    maps = renderer.read_maps(settings)
    write_outputs(maps, args.out)
    passes = ", ".join(f"{k} {v:.1f}" for k, v in maps.timings_ms.items())
    total = sum(maps.timings_ms.values())
    w, h = args.size
    print(
        f"{scene.name}: {scene.triangle_count:,} triangles, {w}x{h}, ms per pass: {passes} "
        f"(frame {total:.1f} ms) -> {args.out}/"
    )
    return 0


def cmd_bench(args: argparse.Namespace) -> int:
    if args.frames < 1:
        raise SettingsError(f"--frames {args.frames} must be at least 1", "give a positive count")
    scene, camera, settings, renderer = _prepare(args)
    gl_renderer = renderer.ctx.info["GL_RENDERER"]
    timer = args.timer
    if timer == "auto":
        software = any(n in gl_renderer.lower() for n in ("llvmpipe", "softpipe", "swiftshader"))
        timer = "wall" if software else "gpu"
    start = time.perf_counter()
    renderer.render(camera, settings, args.size, timing=True, keep_bands=False, timer=timer)
    while time.perf_counter() - start < args.warmup:
        renderer.render(camera, settings, args.size, timing=True, keep_bands=False, timer=timer)
    # Two kinds of frame, alternated: one drawn as an application draws it (every pass
    # submitted, one ctx.finish() at the end, where a viewer swaps), which gives the frame time,
    # and one with a ctx.finish() after every pass, which gives each pass's share (the finishes
    # keep the driver from overlapping one pass with the next, so those laps sum to more).
    # With the GPU timer the frame also gets one timer query around it: its GPU time.
    laps: dict[str, list[float]] = {}
    sums, frames, gpu_frames = [], [], []
    query = renderer.ctx.query(time=True) if timer == "gpu" else None
    for _ in range(args.frames):
        renderer.render(camera, settings, args.size, timing=True, keep_bands=False, timer=timer)
        for k, v in renderer.timings_ms.items():
            laps.setdefault(k, []).append(v)
        sums.append(sum(renderer.timings_ms.values()))
        renderer.ctx.finish()
        start = time.perf_counter()
        with query or contextlib.nullcontext():
            renderer.render(camera, settings, args.size, timing=False, keep_bands=False)
        renderer.ctx.finish()
        frames.append((time.perf_counter() - start) * 1e3)
        if query is not None:
            gpu_frames.append(query.elapsed / 1e6)
    frame_ms = statistics.median(frames)
    result = {
        "scene": scene.name,
        "triangles": scene.triangle_count,
        "size": list(args.size),
        "frames": args.frames,
        "pass_ms_median": {k: round(statistics.median(v), 3) for k, v in laps.items()},
        "pass_sum_ms_median": round(statistics.median(sums), 3),
        "frame_ms_median": round(frame_ms, 3),
        "frame_ms_min": round(min(frames), 3),
        "frame_ms_max": round(max(frames), 3),
        "fps": round(1000.0 / frame_ms, 2),
        **(
            {
                "frame_gpu_ms_median": round(statistics.median(gpu_frames), 3),
                "gpu_fps": round(1000.0 / max(statistics.median(gpu_frames), 1e-6), 2),
            }
            if gpu_frames
            else {}
        ),
        "gl_renderer": gl_renderer,
        "gl_version": renderer.ctx.info["GL_VERSION"],
        "timer": timer,
        "timing": "frame: wall clock of Renderer.render + one ctx.finish(); passes: "
        + (
            "GL timer queries (GPU time) per pass"
            if timer == "gpu"
            else "wall clock per pass closed by ctx.finish() (GL timer queries are unreliable "
            "for draws on llvmpipe)"
        )
        + ", in frames of their own, alternated with the others",
        "settings": json.loads(settings.resolved(scene.diagonal).to_json()),
    }
    if args.json:
        print(json.dumps(result, indent=2))
    else:
        passes = ", ".join(f"{k} {v:.1f}" for k, v in result["pass_ms_median"].items())
        print(
            f"{scene.name}: {scene.triangle_count:,} triangles, {args.size[0]}x{args.size[1]}, "
            f"{args.frames} frames, median ms per pass ("
            + ("GL timer queries" if timer == "gpu" else "a finish after each")
            + f"): {passes} (sum {result['pass_sum_ms_median']:.1f}); frame {frame_ms:.1f} ms = "
            f"{result['fps']:.1f} fps"
            + (
                f" (GPU time {result['frame_gpu_ms_median']:.2f} ms = {result['gpu_fps']:.0f} fps)"
                if gpu_frames
                else ""
            )
            + f" on {result['gl_renderer']}"
        )
    return 0


def cmd_scenes(args: argparse.Namespace) -> int:
    from . import builtin

    for name in builtin.names():
        print(f"{name:10s} {builtin.describe(name)}")
    return 0


def cmd_view(args: argparse.Namespace) -> int:
    from .viewer import run_view

    return run_view(args)


def cmd_reference(args: argparse.Namespace) -> int:
    from .trace import run_reference

    return run_reference(args)


def cmd_compare(args: argparse.Namespace) -> int:
    from .compare import run_compare

    return run_compare(args)


def cmd_animate(args: argparse.Namespace) -> int:
    from .video import run_animate

    return run_animate(args)


COMMANDS = {
    "render": cmd_render,
    "bench": cmd_bench,
    "scenes": cmd_scenes,
    "reference": cmd_reference,
    "compare": cmd_compare,
    "view": cmd_view,
    "animate": cmd_animate,
}


def main(argv: Sequence[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return COMMANDS[args.command](args)
    except ObscuranceError as exc:
        print(f"obscurances: error: {exc}", file=sys.stderr)
        return EXIT_USER_ERROR
    except KeyboardInterrupt:
        print("obscurances: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
