"""``obscurances bench``: every pass timed over many frames, by :mod:`obscurances.timing`."""

from __future__ import annotations

import argparse
import json
import math
import statistics

from ..errors import SettingsError
from ..progress import progress_bar
from ..timing import TIMERS, bench_frames, check_frames, medians, summary
from .args import add_scene_arguments, scene_and_camera, settings_from_args
from .render import prepared_renderer


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "bench", help="time every pass over many frames (the scene counts as dynamic)"
    )
    add_scene_arguments(p)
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
        choices=TIMERS,
        default="auto",
        help="per-pass times: wall clock with a finish after each pass, or GL timer queries "
        "(GPU time); auto: wall on a software rasteriser (llvmpipe, softpipe, SwiftShader), "
        "gpu otherwise; default auto",
    )
    p.add_argument("--json", action="store_true", help="print JSON only")


def _timing_words(timer: str) -> str:
    passes = (
        "GL timer queries (GPU time) per pass"
        if timer == "gpu"
        else "wall clock per pass closed by ctx.finish() (GL timer queries are unreliable "
        "for draws on llvmpipe)"
    )
    return (
        "frame: wall clock of Renderer.render + one ctx.finish(); passes: "
        f"{passes}, in frames of their own, alternated with the others"
    )


def _line(result: dict) -> str:
    passes = ", ".join(f"{k} {v:.1f}" for k, v in result["pass_ms_median"].items())
    gpu = result["timer"] == "gpu"
    w, h = result["size"]
    text = (
        f"{result['scene']}: {result['triangles']:,} triangles, {w}x{h}, {result['frames']} "
        f"frames, median ms per pass ({'GL timer queries' if gpu else 'a finish after each'}): "
        f"{passes} (sum {result['pass_sum_ms_median']:.1f}); frame "
        f"{result['frame_ms_median']:.1f} ms = {result['fps']:.1f} fps"
    )
    if "frame_gpu_ms_median" in result:
        text += f" (GPU time {result['frame_gpu_ms_median']:.2f} ms = {result['gpu_fps']:.0f} fps)"
    return text + f" on {result['gl_renderer']}"


def run(args: argparse.Namespace) -> int:
    check_frames(args.frames)
    if not (math.isfinite(args.warmup) and args.warmup >= 0):  # NaN would end the warm-up at once
        raise SettingsError(
            f"--warmup {args.warmup:g} is not a number of seconds >= 0", "give e.g. --warmup 1"
        )
    settings = settings_from_args(args)
    scene, camera = scene_and_camera(args)
    renderer = prepared_renderer(args, scene)
    # A bar on a terminal only (stderr; --json's stdout stays clean): two frames per step.
    bar = progress_bar(args.frames, "bench", "frame")
    try:
        t = bench_frames(
            renderer, camera, settings, args.size, args.frames, args.warmup, args.timer,
            progress=lambda: bar.update(1),
        )  # fmt: skip
    finally:
        bar.close()
    frames = summary(t.frames)
    result = {
        "scene": scene.name,
        "triangles": scene.triangle_count,
        "size": list(args.size),
        "frames": args.frames,
        "pass_ms_median": medians(t.laps),
        "pass_sum_ms_median": round(statistics.median(t.sums), 3),
        "frame_ms_median": frames["median"],
        "frame_ms_min": frames["min"],
        "frame_ms_max": frames["max"],
        "fps": round(1000.0 / statistics.median(t.frames), 2),
    }
    if t.gpu_frames:
        gpu = statistics.median(t.gpu_frames)
        result["frame_gpu_ms_median"] = round(gpu, 3)
        result["gpu_fps"] = round(1000.0 / max(gpu, 1e-6), 2)
    result |= {
        "gl_renderer": renderer.ctx.info["GL_RENDERER"],
        "gl_version": renderer.ctx.info["GL_VERSION"],
        "timer": t.timer,
        "timing": _timing_words(t.timer),
        "settings": json.loads(settings.resolved(scene.diagonal).to_json()),
    }
    print(json.dumps(result, indent=2) if args.json else _line(result))
    return 0
