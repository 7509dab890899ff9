"""The low band from the scene (``--low-source voxels``, the default where the scene is at hand)
against facae27's default, on the nine scenes of the quality report: quality against the scene
reference per band and combined, the frame interleaved against facae27's, the persistent grid's
cost model (first frame, steady state, the ``slide`` animation, GPU bytes against triangles and
resolution) and the choice between a counting grid and a static + dynamic pair. Writes
docs/bench/voxels.json and docs/voxels.md.

    python benchmarks/voxels.py [--size 400x300] [--spp 128] [--scenes default,wall,...]
                                [--rounds 3] [--cache DIR] [--anim-frames 12]

The scene and height-field references come from estimators.py's cache (``references``), the
metrics from its ``measure``, facae27's default from its ``facae27``; nothing is copied.
"""

from __future__ import annotations

import argparse
import statistics
import sys
from pathlib import Path

from common import REFERENCE_CACHE, found_scenes, load
from estimators import facae27, measure, references
from toolkit import (
    BENCH,
    MODELS,
    ROOT,
    finished,
    interleaved_frames,
    md_table,
    provenance,
    write_json,
)

from obscurances import Renderer, SSOSettings
from obscurances.animation import Animation
from obscurances.camera import Camera
from obscurances.loaders import load_scene
from obscurances.parsing import parse_size
from obscurances.settings import BANDS
from obscurances.timing import wall_ms

BASE = "facae27 default (screen)"
GRID_ALONE = "facae27, voxels 128 (grid alone)"
NEW = "default (voxels 128, grid alone)"
MAPS = (*BANDS, "obscurance")


def configs() -> dict[str, SSOSettings]:
    new = SSOSettings()
    out = {
        BASE: facae27(),
        GRID_ALONE: facae27().replace(low_source="voxels", voxel_near=0.0),
        NEW: new,
        "default, voxels 64": new.replace(voxel_resolution=64),
        "default, voxels 256": new.replace(voxel_resolution=256),
        "default, voxel-near 0.1": new.replace(voxel_near=0.1),
        "default, voxel-near 0.2": new.replace(voxel_near=0.2),
    }
    return {k: s.validate() for k, s in out.items()}


def _frame(renderer, camera, size, settings, timing=False) -> float:
    def draw():
        renderer.render(camera, settings, size, timing=timing, keep_bands=False)
        renderer.ctx.finish()

    return wall_ms(draw)


def grid_costs(renderer, camera, size, settings: SSOSettings, rounds: int) -> dict:
    """The grid's first frame (made afresh: every triangle voxelised) and its steady state
    (nothing moved: none), whole frames and the voxelize lap, medians over ``rounds``."""
    first, first_vox, steady, steady_vox = [], [], [], []
    for _ in range(rounds):
        renderer.voxelizer.invalidate()
        first.append(_frame(renderer, camera, size, settings))
        renderer.voxelizer.invalidate()
        _frame(renderer, camera, size, settings, timing=True)
        first_vox.append(renderer.timings_ms["voxelize"])
        steady.append(_frame(renderer, camera, size, settings))
        _frame(renderer, camera, size, settings, timing=True)
        steady_vox.append(renderer.timings_ms["voxelize"])
    med = statistics.median
    return {
        "first_ms": med(first),
        "first_voxelize_ms": med(first_vox),
        "steady_ms": med(steady),
        "steady_voxelize_ms": med(steady_vox),
        "steady_triangles": renderer.voxelizer.triangles_added,
        "grid": list(renderer.voxel_constants.shape),
        "gpu_bytes": renderer.voxelizer.nbytes,
    }


def run_scene(renderer, name, models, size, cfg, spp, cache, rounds) -> dict:
    scene, camera = load(name, models, size)
    renderer.set_scene(scene)
    renderer.render(camera, cfg[BASE], size)
    refs = references(name, scene, renderer.read_maps(cfg[BASE]), spp, cache)
    rec: dict = {"triangles": int(scene.triangle_count), "configs": {}, "grid": {}}
    for k, s in cfg.items():
        renderer.render(camera, s, size)
        m = measure(renderer.read_maps(s).arrays(), refs)
        rec["configs"][k] = {"scene": m["scene"], "heightfield": m["heightfield"]}
        if renderer.low_source.name == "VOXELS" and k != GRID_ALONE:
            rec["grid"][k] = grid_costs(renderer, camera, size, s, rounds)
    rec["frame_ms"] = interleaved_frames(renderer, camera, cfg, size, rounds)
    return rec


def animation(ctx, size, cfg, frames: int, rounds: int) -> dict:
    """The ``slide`` animation: per frame of it (the box moved) the whole frame of facae27's
    default, its grid-alone low band and the default, each in a renderer of its own (each grid
    kept between its frames), interleaved frame by frame; the triangles voxelised per frame;
    and what the two ways to follow a moving part pay beyond drawing it once: the counting
    grid's second voxelisation of the part (at the positions it left, −1), against a static +
    dynamic pair's clear of its dynamic grid (and its second image load at every step of every
    ray, which the trace's lap bounds)."""
    anim = Animation(load_scene("slide"))
    camera = Camera((0.6, 1.6, 4.2), (0.0, 0.6, 0.5), fov=50.0).with_clip_planes(anim.bounds)
    names = (BASE, GRID_ALONE, NEW)
    renderers = {k: Renderer(ctx) for k in names}
    times: dict[str, list[float]] = {k: [] for k in names}
    added, period = [], 4.0
    for i in range(frames * rounds + 1):
        scene = anim.scene_at(period * i / (frames * rounds))
        for k in names:
            renderers[k].set_scene(scene)
            ms = _frame(renderers[k], camera, size, cfg[k])
            if i:  # the first frame makes the grids
                times[k].append(ms)
            if i and k == NEW:
                added.append(renderers[k].voxelizer.triangles_added)
    r = renderers[NEW]
    _frame(r, camera, size, cfg[NEW], timing=True)
    trace_ms = r.timings_ms["low"]
    vox = r.voxelizer
    index, box = next((i, g) for i, g in enumerate(r.gbuffer._parts) if g.part.name == "box")

    def again() -> None:  # the box removed and drawn again where it is: the grid unchanged
        vox._bind(r.voxel_constants)
        vox._draw(box, vox._old_positions(index, box.part), -1)
        vox._draw(box, box.positions[0], +1)
        r.ctx.finish()

    def clear() -> None:  # as large as a dynamic grid's counts
        vox.colours.write(vox._zeros)
        r.ctx.finish()

    draw_ms = statistics.median(wall_ms(again) for _ in range(9)) / 2
    clear_ms = statistics.median(wall_ms(clear) for _ in range(9))
    grid = list(r.voxel_constants.shape)
    for k in names:
        renderers[k].release()
    return {
        "frames": frames * rounds,
        "frame_ms": {k: statistics.median(v) for k, v in times.items()},
        "triangles_per_frame": statistics.median(added),
        "box_triangles": len(box.part.faces),
        "grid": grid,
        "part_draw_ms": draw_ms,
        "grid_clear_ms": clear_ms,
        "trace_ms": trace_ms,
    }


# ---------------------------------------------------------------------------------- report
def _ratio(rec: dict, k: str) -> float:
    return rec["frame_ms"][k] / rec["frame_ms"][BASE]


def summary(result: dict) -> list[str]:
    scenes = result["scenes"]
    rows = []
    for c in result["configs"]:
        a = {m: sum(s["configs"][c]["scene"][m]["mae"] for s in scenes.values()) for m in MAPS}
        b = {m: sum(s["configs"][BASE]["scene"][m]["mae"] for s in scenes.values()) for m in MAPS}
        better = sum(
            s["configs"][c]["scene"]["obscurance"]["mae"]
            <= min(s["configs"][k]["scene"]["obscurance"]["mae"] for k in (BASE, GRID_ALONE))
            for s in scenes.values()
        )
        ratio = statistics.median(_ratio(s, c) for s in scenes.values())
        cells = [f"{100 * (1 - a[m] / b[m]):.0f} %" for m in MAPS]
        rows.append([c, *cells, f"{better} of {len(scenes)}", f"{ratio:.2f}"])
    return [
        "## Summary: share of facae27's MAE removed, pooled over the scenes",
        "",
        "1 − Σ MAE / Σ MAE of facae27's default, against the scene reference. *No worse*: "
        "scenes where the combined MAE is at most the better of facae27's screen and grid-alone "
        "low bands (issue 20's bar). Frame: median over the scenes of the ratio to facae27's "
        "frame (interleaved, same process; a static scene: the grid's steady state).",
        "",
        *md_table("configuration | low | mid | high | combined | no worse | frame × facae27", rows),
    ]


def per_scene(result: dict) -> list[str]:
    names = list(result["scenes"])
    out = []
    for title, key in (
        ("Combined MAE / SSIM against the scene reference", "obscurance"),
        ("Low band MAE / SSIM against the scene reference's low band", "low"),
    ):
        rows = []
        for c in result["configs"]:
            row = [c]
            for n in names:
                o = result["scenes"][n]["configs"][c]["scene"][key]
                row.append(f"{o['mae']:.3f} / {o['ssim']:.2f}")
            rows.append(row)
        out += ["", f"## {title}", "", *md_table(["configuration", *names], rows)]
    rows = []
    for c in result["configs"]:
        row = [c]
        for n in names:
            o = result["scenes"][n]["configs"][c]["heightfield"]["mid"]
            row.append(f"{o['mae']:.3f} / {o['ssim']:.2f}")
        rows.append(row)
    out += [
        "",
        "## The mid band's structure: MAE / SSIM against the height field (bar SSIM 0.80)",
        "",
        "facae27's mid band is one slice of 6 steps at half size; the default's one slice of 2 "
        "at full size (`settings/options.py`, DEFAULT_MID).",
        "",
        *md_table(["configuration", *names], rows),
    ]
    return out


def cost_model(result: dict) -> list[str]:
    rows = []
    for n, s in result["scenes"].items():
        for c, g in s["grid"].items():
            rows.append(
                [
                    n,
                    f"{s['triangles']:,}",
                    c,
                    "×".join(str(d) for d in g["grid"]),
                    f"{g['gpu_bytes'] / 2**20:.1f} MiB",
                    f"{g['first_ms']:.0f}",
                    f"{g['first_voxelize_ms']:.0f}",
                    f"{g['steady_ms']:.0f}",
                    f"{g['steady_voxelize_ms']:.1f}",
                    str(g["steady_triangles"]),
                    f"{s['frame_ms'][BASE]:.0f}",
                    f"{_ratio(s, c):.2f}",
                ]
            )
    return [
        "",
        "## The persistent grid's cost: first frame, steady state, memory",
        "",
        "First frame: the grid made afresh (every triangle voxelised once), whole frame and "
        "its voxelize lap (a finish after each pass). Steady: the next frames of a static "
        "scene (triangles voxelised: the pass's counter). GPU bytes: the R32UI counts and the "
        "RGBA8 colours, 8 bytes a cell (a zeroed buffer of 4 bytes a cell clears them when "
        "the grid is made). × facae27: the interleaved steady-state frame.",
        "",
        *md_table(
            "scene | triangles | configuration | grid | GPU bytes | first frame ms "
            "| first voxelize ms | steady frame ms | steady voxelize ms | steady triangles "
            "| facae27 frame ms | × facae27",
            rows,
        ),
    ]


def animation_section(a: dict) -> list[str]:
    rows = [[k, f"{v:.0f}", f"{v / a['frame_ms'][BASE]:.2f}"] for k, v in a["frame_ms"].items()]
    return [
        "",
        "## The `slide` animation: a moving part",
        "",
        f"{a['frames']} frames of the animation, the box moved at every one; each "
        "configuration in a renderer of its own (its grid kept), drawing each frame in turn. "
        f"Triangles voxelised per frame by the default (median): {a['triangles_per_frame']:.0f}"
        f", the box's {a['box_triangles']} (and as many taken away at the positions it left).",
        "",
        *md_table("configuration | frame ms | × facae27 (bar 1.5)", rows),
        "",
        "Following a moving part, on this grid "
        f"({'×'.join(str(d) for d in a['grid'])}), beyond drawing the part once: the counting "
        f"grid draws it a second time, at the positions it left ({a['part_draw_ms']:.2f} ms "
        "a frame); a static + dynamic pair clears its dynamic grid every frame "
        f"({a['grid_clear_ms']:.2f} ms for a grid this size) and loads a second cell at every "
        "step of every ray, in a trace whose lap is "
        f"{a['trace_ms']:.1f} ms here (the trace is bound by its loads: a second one adds a "
        "share of that lap every frame, moving part or not). `VoxelizePass` keeps the counting "
        "grid: its extra cost is the moving part's alone, none for a static scene, and "
        "overlapping parts stay exact.",
    ]


def report(result: dict) -> list[str]:
    head = [
        "# The low band from the scene: the persistent voxel grid and the screen's near field",
        "",
        "Generated by `benchmarks/voxels.py` from `docs/bench/voxels.json`; nothing here is "
        "typed by hand.",
        f"Command: `{result['command']}`, {result['date']}, {result['size']} pixels, scene "
        f"and height-field references at {result['spp']} rays per pixel (estimators.py's "
        f"cache), on {result['gl_renderer']} ({result['machine']['cpus']} CPU cores shared "
        "with other work, load average at the start "
        f"{(result['machine'].get('loadavg_start') or ['?'])[0]}): the times are a software "
        "rasteriser's on a shared machine, indicative of the ratio only.",
        "",
        "The default (`--low-source auto`: voxels where the scene's geometry is at hand) "
        "traces the low band through the grid; `--voxel-near F` takes the first F of its "
        "reach from the depth buffer (the horizon estimator with its screen reach cut) and "
        "multiplies it with the grid's rest (docs/algorithm.md, section 3.3). facae27's "
        "default is the baseline; its grid-alone low band is the `voxels 128` of the issue.",
        "",
    ]
    return [
        *head,
        *summary(result),
        *per_scene(result),
        *cost_model(result),
        *animation_section(result["animation"]),
    ]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--size", default="400x300")
    ap.add_argument("--spp", type=int, default=128)
    ap.add_argument("--scenes", default=None, help="default: the nine found under --models")
    ap.add_argument("--models", type=Path, default=MODELS)
    ap.add_argument("--cache", type=Path, default=REFERENCE_CACHE)
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--anim-frames", type=int, default=12)
    ap.add_argument("--json", type=Path, default=BENCH / "voxels.json")
    ap.add_argument("--doc", type=Path, default=ROOT / "docs" / "voxels.md")
    args = ap.parse_args(argv)
    size = parse_size(args.size)
    args.cache.mkdir(parents=True, exist_ok=True)
    cfg = configs()
    names = args.scenes.split(",") if args.scenes else list(found_scenes(args.models))
    renderer = Renderer()
    result = provenance(
        size=args.size,
        spp=args.spp,
        gl_renderer=renderer.ctx.info["GL_RENDERER"],
        configs={k: s.to_dict() for k, s in cfg.items()},
        scenes={},
    )
    for name in names:
        rec = run_scene(renderer, name, args.models, size, cfg, args.spp, args.cache, args.rounds)
        result["scenes"][name] = rec
        c = {k: round(v["scene"]["obscurance"]["mae"], 3) for k, v in rec["configs"].items()}
        print(f"{name}: combined MAE {c}", flush=True)
        write_json(args.json, result)
    result["animation"] = animation(renderer.ctx, size, cfg, args.anim_frames, args.rounds)
    write_json(args.json, finished(result))
    args.doc.write_text("\n".join(report(result)) + "\n", encoding="utf-8")
    print(f"wrote {args.json} and {args.doc}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
