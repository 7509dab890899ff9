"""``obscurances reference``: ray-traced reference obscurances at the SSO G-buffer's pixels."""

from __future__ import annotations

import argparse

from .args import add_scene_arguments, scene_and_camera, settings_from_args
from .render import prepared_renderer


def add_parser(sub: argparse._SubParsersAction) -> None:
    """The render flags plus --spp, --threads, --heightfield, --out. ``--seed`` (a render flag)
    also seeds the ray directions: it changes the traced maps' noise, not their meaning."""
    p = sub.add_parser(
        "reference",
        help="ray-trace reference obscurances at the pixels of the SSO G-buffer (embreex)",
        description="Render the SSO G-buffer for the camera, trace SPP cosine-weighted rays per "
        "pixel against the whole scene (or the depth buffer with --heightfield) and write "
        "reference.npz (the maps.npz arrays plus spp) and the render PNGs.",
    )
    add_scene_arguments(p)
    p.add_argument("--spp", type=int, default=256, help="rays per pixel; default 256")
    p.add_argument(
        "--threads", type=int, default=2, help="tracing threads (same result for any); default 2"
    )
    p.add_argument(
        "--heightfield",
        action="store_true",
        help="trace against the depth buffer as a height field instead of the scene",
    )
    p.add_argument(
        "--out", default="reference", metavar="DIR", help="output folder; default ./reference"
    )


def run(args: argparse.Namespace) -> int:
    from ..output import check_out
    from ..trace import check_spp, check_threads, trace_reference, write_reference

    check_spp(args.spp)
    check_threads(args.threads)
    check_out(args.out)  # an --out that cannot be written is refused before the trace
    settings = settings_from_args(args)
    scene, camera = scene_and_camera(args)
    renderer = prepared_renderer(args, scene)
    renderer.render(camera, settings, args.size)
    maps = renderer.read_maps(settings)
    result = trace_reference(
        scene,
        maps,
        settings,
        spp=args.spp,
        seed=0 if args.seed is None else int(args.seed),
        heightfield=args.heightfield,
        progress=True,
        threads=args.threads,
    )
    write_reference(result, args.out)
    w, h = args.size
    what = "height field" if args.heightfield else "scene"
    print(
        f"{scene.name}: {result.triangles:,} triangles ({what}), {w}x{h}, {args.spp} spp, "
        f"{result.rays:,} rays in {result.seconds:.1f} s = {result.rays_per_second / 1e6:.2f} M "
        f"rays/s (BVH {result.build_seconds:.2f} s) -> {args.out}/"
    )
    return 0
