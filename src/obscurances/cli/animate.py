"""``obscurances animate``: an animated scene into an MP4, a GIF or PNG frames
(:func:`obscurances.video.write_animation`)."""

from __future__ import annotations

import argparse
import os
import time

from ..animation import Animation, animation_for
from ..errors import ObscuranceError, display
from ..video import DEFAULT_FPS, MAPS, MAX_FPS, SEQUENCE_PATTERN
from .args import add_scene_arguments, camera_from_flags, load_scene_for, settings_from_args


def _add_animation_arguments(p: argparse.ArgumentParser) -> None:
    a = p.add_argument_group("animation")
    a.add_argument(
        "--out",
        default="animation.mp4",
        metavar="PATH",
        help="FILE.mp4 (H.264; needs the 'video' extra), FILE.gif, a folder DIR/ for PNGs "
        f"{SEQUENCE_PATTERN.replace('%', '%%')}, or a pattern such as frames/f_%%04d.png; "
        "written whole or not at all; default animation.mp4",
    )
    a.add_argument(
        "--frames",
        type=int,
        default=None,
        metavar="N",
        help="number of frames; default one loop of the animation at --fps",
    )
    a.add_argument(
        "--fps",
        type=float,
        default=DEFAULT_FPS,
        metavar="F",
        help=f"frames per second of animation time and of the video, range (0, {MAX_FPS:g}]; "
        f"default {DEFAULT_FPS:g}",
    )
    a.add_argument(
        "--start",
        type=float,
        default=0.0,
        metavar="SECONDS",
        help="animation time of the first frame; default 0",
    )
    a.add_argument(
        "--map",
        choices=MAPS,
        default="final",
        help="what each frame shows: the lit image, a map (as the PNGs of 'render') or the "
        "Figure 3 panel; default final",
    )
    path = a.add_mutually_exclusive_group()
    path.add_argument(
        "--orbit",
        action="store_true",
        help="orbit the camera once round the target per loop (the default for scenes "
        "without an animation of their own: every model file, whose loop is 8 s, 240 frames "
        "at 30 fps)",
    )
    path.add_argument(
        "--still",
        action="store_true",
        help="keep the camera still, even where the scene has a camera path of its own",
    )


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "animate",
        help="render an animated scene (moving objects, a camera path) into an MP4, a GIF or "
        "PNG frames",
        description="Render frames of an animated scene at t = start + i / fps into a video, "
        "a GIF or PNG frames. Built-in animated scenes move parts (default: the sphere rolls "
        "along the red wall; slide: a box slides off its wall) or the camera (city: a dolly); "
        "any other scene or model is orbited. Every render flag applies.",
    )
    add_scene_arguments(p)
    _add_animation_arguments(p)


def animation_from_args(args: argparse.Namespace) -> Animation:
    """The :class:`Animation` that ``animate``'s scene and camera flags ask for."""
    scene = load_scene_for(args)
    path = "still" if args.still else "orbit" if args.orbit else "auto"
    return animation_for(scene, path, camera_from_flags(args, scene), args.fov)


def run(args: argparse.Namespace) -> int:
    from ..api import check_memory
    from ..gl import is_software
    from ..output import check_reachable
    from ..renderer import Renderer
    from ..video import check_timing, parse_target, require_ffmpeg, write_animation

    check_timing(args.frames, args.fps, args.start)
    check_reachable(args.out)
    ext = os.path.splitext(os.fspath(args.out).rstrip("/" + os.sep))[1].lower()
    if ext in (".mp4", ".gif") and os.path.isdir(args.out):  # not a frames folder by accident
        raise ObscuranceError(
            f"--out '{display(args.out)}' is a folder, not a {ext} file",
            f"give another {ext} name, or move the folder away",
        )
    target = parse_target(args.out)  # before the slow part: a bad --out fails at once
    if target.kind == "mp4":
        require_ffmpeg()
    settings = settings_from_args(args, sequence=True)  # accumulates unless --no-temporal
    animation = animation_from_args(args)
    renderer = Renderer()
    renderer.check_size(args.size)
    check_memory(args.size, is_software(renderer.ctx), animation.base)  # its textures too
    started = time.perf_counter()
    count = args.frames if args.frames is not None else max(1, round(animation.period * args.fps))
    path = write_animation(
        animation,
        args.out,
        size=args.size,
        frames=count,
        fps=args.fps,
        start=args.start,
        settings=settings,
        image=args.map,
        renderer=renderer,
        progress=True,
    )
    per_frame = (time.perf_counter() - started) / count * 1e3
    w, h = args.size
    loop = animation.period
    print(
        f"{animation.name}: {count} frames {w}x{h} at {args.fps:g} fps ({count / args.fps:.2f} s "
        f"from t = {args.start:g} s, {count / args.fps / loop:.2f} of its {loop:g} s loop = "
        f"{round(loop * args.fps)} frames), {per_frame:.0f} ms per frame -> {path}"
    )
    return 0
