"""``obscurances view``: the live viewer (:class:`obscurances.viewer.Viewer`) from the flags."""

from __future__ import annotations

import argparse
from pathlib import Path

from ..errors import ObscuranceError, SettingsError
from ..timing import check_frames
from .args import (
    add_scene_arguments,
    camera_from_flags,
    default_camera,
    load_scene_for,
    settings_from_args,
)


def configure_parser(p: argparse.ArgumentParser) -> None:
    from ..viewer.modes import VIEW_MODES

    add_scene_arguments(p)  # SCENE_OR_MODEL, --size (the window), camera and every setting
    v = p.add_argument_group("viewer")
    v.add_argument(
        "--view",
        default="final",
        choices=[m.key for m in VIEW_MODES],
        help="initial view mode; default final",
    )
    v.add_argument(
        "--reference",
        metavar="FILE.npz",
        help="a reference maps.npz (an 'obscurance' (H, W) array, optionally 'view' "
        "and 'projection') for the compare views",
    )
    v.add_argument(
        "--animate",
        action="store_true",
        help="move objects every frame, as 'obscurances animate' does (obscurances.animation: "
        "the default scene's sphere rolls along the red wall, slide's box slides off its wall; "
        "other scenes get an orbiting sphere); the camera stays yours; P pauses",
    )
    h = p.add_argument_group("headless and scripted runs")
    h.add_argument(
        "--frames",
        type=int,
        metavar="N",
        help="render N frames, write --screenshot and exit 0 (default: run until closed)",
    )
    h.add_argument(
        "--screenshot",
        metavar="FILE.png",
        help="write what the window shows on exit; F12 writes its folders beside it",
    )
    h.add_argument("--hide-ui", action="store_true", help="start without the panel and overlay")
    h.add_argument(
        "--replay",
        metavar="FILE.json",
        help="scripted events applied at given frames (see obscurances.viewer)",
    )


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "view",
        help="open a window with live SSO and a panel of every setting",
        description="Live Screen Space Obscurances in a window. Left drag orbits, middle or "
        "shift drag pans, wheel zooms, right button + WASD flies, F frames, F5 "
        "reloads shaders, F12 writes a screenshot and maps.npz, P pauses, H hides "
        "the panel, Esc quits; drop a model file on the window to load it.",
    )
    configure_parser(p)


def view_settings(args: argparse.Namespace):
    """The settings the view starts from: a live view is a sequence of frames, so it
    accumulates unless ``--no-temporal`` (or the settings file) says otherwise."""
    return settings_from_args(args, sequence=True)


# The largest window side refused without asking GL: OpenGL 4.5 guarantees textures and
# renderbuffers of 16384 a side (the spec's table 23.53, minimum MAX_TEXTURE_SIZE and
# MAX_RENDERBUFFER_SIZE), which the viewer's targets are; render asks its GL for the exact limit.
MAX_WINDOW_SIDE = 16384


def check_window_size(size: tuple[int, int]) -> tuple[int, int]:
    """``--size`` of the window, checked as ``render`` checks it but before any window or GL
    exists: within GL 4.5's guaranteed side and within memory (issue 23: 20000x20000 wrote a
    black screenshot with exit 0; 65536x10 and 100000x100000 died with X errors)."""
    from ..api import check_memory

    w, h = size
    if w > MAX_WINDOW_SIDE or h > MAX_WINDOW_SIDE:
        raise SettingsError(
            f"window size {w}x{h} is outside 1x1 .. {MAX_WINDOW_SIDE}x{MAX_WINDOW_SIDE} (the "
            "largest GL 4.5 guarantees)",
            f"give --size WxH with both sides between 1 and {MAX_WINDOW_SIDE}, or render it "
            "with 'obscurances render'",
        )
    check_memory(size, software=True)  # the driver is not known yet: the larger estimate
    return size


def viewer_from_args(args: argparse.Namespace):
    """The :class:`~obscurances.viewer.Viewer` the flags ask for; every user error is raised
    before a window opens."""
    from ..api import check_memory
    from ..viewer import ReferenceMaps, Viewer, load_replay
    from ..viewer.modes import check_mode, view_mode

    check_frames(args.frames)
    check_window_size(args.size)
    if args.screenshot and Path(args.screenshot).suffix.lower() != ".png":
        raise ObscuranceError(
            f"--screenshot '{args.screenshot}' is not a .png path",
            "give a file name ending in .png",
        )
    settings = view_settings(args)
    mode = view_mode(args.view)
    replay = load_replay(args.replay) if args.replay else {}
    reference = ReferenceMaps(args.reference) if args.reference else None
    check_mode(mode, reference is not None)
    scene = load_scene_for(args)
    check_memory(args.size, software=True, scene=scene)  # its textures too, before the window
    camera = (
        camera_from_flags(args, scene)
        or (reference.camera(scene) if reference is not None else None)
        or default_camera(args, scene)
    )
    return Viewer(
        scene,
        camera,
        settings,
        size=args.size,
        view=args.view,
        reference=reference,
        replay=replay,
        animate=args.animate,
        frames=args.frames,
        screenshot=args.screenshot,
        hide_ui=args.hide_ui,
        settings_path=args.settings,
    )


def run(args: argparse.Namespace) -> int:
    viewer = viewer_from_args(args)
    try:
        return viewer.run()
    finally:
        viewer.close()
