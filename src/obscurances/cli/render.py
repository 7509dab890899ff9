"""``obscurances render``: a scene's maps, images and panel into a folder."""

from __future__ import annotations

import argparse

from ..timing import check_frames
from .args import add_scene_arguments, scene_and_camera, settings_from_args


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("render", help="render a scene's maps, images and panel into a folder")
    add_scene_arguments(p)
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


def prepared_renderer(args: argparse.Namespace, scene):
    """A :class:`~obscurances.renderer.Renderer` holding ``scene``, ``--size`` checked."""
    from ..api import check_memory
    from ..gl import is_software
    from ..renderer import Renderer

    renderer = Renderer()
    renderer.check_size(args.size)
    check_memory(args.size, is_software(renderer.ctx), scene)  # before the work, textures too
    renderer.set_scene(scene)
    return renderer


# The steps of a render the progress bar counts besides its frames: the untimed first frame
# (it compiles the programs), reading the maps back, and each output file.
_FIXED_STEPS = 2


def run(args: argparse.Namespace) -> int:
    from ..output import check_out, output_writers, write_files
    from ..progress import progress_bar
    from ..video import MAX_FRAMES

    check_frames(args.frames, MAX_FRAMES)  # animate's bound: a count that ends
    check_out(args.out)  # an --out that cannot be written is refused before the render
    settings = settings_from_args(args, sequence=args.frames > 1)
    scene, camera = scene_and_camera(args)
    renderer = prepared_renderer(args, scene)
    # A bar on a terminal (a 6000x6000 render took minutes without a word, issue 23); the
    # output files join its total once the maps are read back and their writers known.
    bar = progress_bar(args.frames + _FIXED_STEPS, "render", "step")
    try:
        renderer.render(camera, settings, args.size)  # compiles the programs: not timed
        bar.update(1)
        renderer.reset_history()
        renderer.accumulate(camera, settings, args.size, args.frames, timing=True)
        bar.update(args.frames)
        maps = renderer.read_maps(settings)
        writers = output_writers(maps)
        bar.total += len(writers)
        bar.update(1)
        write_files(args.out, writers, lambda name: bar.update(1))
    finally:
        bar.close()
    passes = ", ".join(f"{k} {v:.1f}" for k, v in maps.timings_ms.items())
    total = sum(maps.timings_ms.values())
    w, h = args.size
    print(
        f"{scene.name}: {scene.triangle_count:,} triangles, {w}x{h}, ms per pass: {passes} "
        f"(frame {total:.1f} ms) -> {args.out}/"
    )
    return 0
