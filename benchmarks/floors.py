"""Per-pass floors (issue 21, step 1): every image pass against a pass that reads the same inputs
and writes the same targets with no work (its bandwidth floor), the G-buffer against the same
mesh drawn into a depth buffer alone (the depth-only floor), timed interleaved in one process.

    python benchmarks/floors.py [--model PATH] [--size 800x600] [--cameras interior,auto]
        [--rounds 7] [--frames 2] [--warmup 1] [--timer wall|cpu|gpu]
        [--json docs/bench/floors.json]

Clocks (``--timer``): the wall clock by default, every measurement closed by a finish;
``cpu``, this process's CPU time (every thread: llvmpipe's rasteriser threads too), which the other
work of a shared machine disturbs far less; ``gpu``, GL timer queries, for a GPU driver.
Per round and camera, in turn: one frame with a finish after every pass
(``Renderer.render(timing=True)``: its laps are the passes' times), the floor of every lap, the
depth-only floor, and one frame as an application draws it (one finish at the end). Medians over
all rounds. The floor of a lap replays each full-screen draw the lap made (recorded from
``FullscreenPass._draw`` during a first frame) with a generated shader that binds the same
textures as read-only images, loads from each of them every texel the output pixel covers (the
one texel it falls in where the input is smaller, as the combination's upsampling reads it) and
writes their sum to every render target the draw wrote: what the pass cannot do without, on this
GL, whatever its arithmetic. A pass's ratio to its floor says how compute-bound it is.
"""

from __future__ import annotations

import argparse
import datetime
import json
import statistics
import sys
import time
from pathlib import Path

from toolkit import BENCH, CAMERAS, SPONZA, git_state, loadavg, machine, shown

from obscurances.parsing import parse_size
from obscurances.timing import cpu_ms, query_ms, wall_ms, warm_up

OUT = BENCH / "floors.json"
# GL image formats of the passes' textures, by (components, dtype) (passes/base.py's formats).
IMAGE_FORMATS = {
    (4, "f4"): "rgba32f",
    (2, "f4"): "rg32f",
    (1, "f4"): "r32f",
    (4, "f2"): "rgba16f",
    (2, "f2"): "rg16f",
    (1, "f2"): "r16f",
}

_DEPTH_VS = """#version 450 core
uniform mat4 u_view;
uniform mat4 u_projection;
in vec3 in_position;
void main() { gl_Position = u_projection * (u_view * vec4(in_position, 1.0)); }
"""
_DEPTH_FS = "#version 450 core\nvoid main() {}\n"


def depth_only_draw(renderer, camera, size, measure=wall_ms):
    """A callable timing (with ``measure``, a clock of :mod:`obscurances.timing`) one draw of
    the renderer's scene (as its G-buffer pass uploaded it) into a depth buffer alone: no colour
    target, an empty fragment shader. The least any rasterisation of this scene at this size
    costs on this GL, whatever is drawn into it."""
    import moderngl
    import numpy as np

    ctx = renderer.ctx
    program = ctx.program(vertex_shader=_DEPTH_VS, fragment_shader=_DEPTH_FS)
    aspect = size[0] / size[1]
    for name, m in (("u_view", camera.view()), ("u_projection", camera.projection(aspect))):
        program[name].write(np.ascontiguousarray(np.asarray(m).T, np.float32).tobytes())
    vaos = [
        ctx.vertex_array(
            program,
            [(part.positions[0], "3f", "in_position")],
            index_buffer=part.index,
            index_element_size=4,
        )
        for part in renderer.gbuffer._parts
    ]
    fbo = ctx.framebuffer(depth_attachment=ctx.depth_renderbuffer(tuple(size)))

    def draw() -> None:
        fbo.use()
        fbo.clear(depth=1.0)
        ctx.enable(moderngl.DEPTH_TEST)
        ctx.disable(moderngl.CULL_FACE)
        for vao in vaos:
            vao.render(moderngl.TRIANGLES)
        ctx.finish()

    def timed() -> float:
        ctx.finish()
        return measure(draw)

    return timed


def record_draws(renderer, render) -> list[tuple[str, list]]:
    """Run ``render()`` (one frame with ``timing=True``) and return, per lap in order, the
    full-screen draws made in it: (output framebuffer, {uniform name: texture read})."""
    from obscurances.passes.base import FullscreenPass
    from obscurances.timing import PassClock

    events: list = []
    draw, lap = FullscreenPass._draw, PassClock.lap

    def recording_draw(self, program, constants, textures, fbo=None):
        events.append(
            ("draw", fbo or self.fbo, {k: t for k, t in textures.items() if k in program})
        )
        return draw(self, program, constants, textures, fbo)

    def recording_lap(self, name):
        events.append(("lap", name))
        return lap(self, name)

    FullscreenPass._draw, PassClock.lap = recording_draw, recording_lap
    try:
        render()
    finally:
        FullscreenPass._draw, PassClock.lap = draw, lap
    laps, pending = [], []
    for e in events:
        if e[0] == "draw":
            pending.append(e[1:])
        else:
            laps.append((e[1], pending))
            pending = []
    return laps


def floor_source(textures: dict, targets: int, out_size: tuple[int, int]) -> str:
    """The fragment shader of one draw's floor: every input texel the pixel covers loaded once,
    their sum written to each of ``targets`` outputs."""
    lines = ["#version 450 core"]
    body = ["    ivec2 pixel = ivec2(gl_FragCoord.xy);", "    vec4 s = vec4(0.0);"]
    for i, t in enumerate(textures.values()):
        lines.append(
            f"layout({IMAGE_FORMATS[(t.components, t.dtype)]}) readonly uniform image2D u{i};"
        )
        # k x k texels per pixel where the input is k times larger, else the one it falls in.
        k = max(1, round(t.size[0] / out_size[0]))
        if k == 1:
            sx, sy = (f"{t.size[a] / out_size[a]:.9g}" for a in (0, 1))
            body.append(f"    s += imageLoad(u{i}, ivec2(vec2(pixel) * vec2({sx}, {sy})));")
        else:
            body += [
                f"    for (int j = 0; j < {k * k}; ++j)",
                f"        s += imageLoad(u{i}, pixel * {k} + ivec2(j % {k}, j / {k}));",
            ]
    lines += [f"layout(location = {j}) out vec4 o{j};" for j in range(targets)]
    body += [f"    o{j} = s;" for j in range(targets)]
    return "\n".join([*lines, "void main() {", *body, "}", ""])


def floor_draws(ctx, programs, draws: list):
    """A callable drawing the floors of a lap's draws, then finishing."""
    import moderngl

    from obscurances.gl import shader_source

    vertex = shader_source("fullscreen.vert")
    prepared = []
    for fbo, textures in draws:
        targets = len(fbo.color_attachments)
        source = floor_source(textures, targets, fbo.size)
        key = ("floor", source)
        if key not in programs:
            programs[key] = ctx.program(vertex_shader=vertex, fragment_shader=source)
        program = programs[key]
        prepared.append((program, ctx.vertex_array(program, []), fbo, list(textures.values())))

    def draw() -> None:
        for program, vao, fbo, textures in prepared:
            for unit, t in enumerate(textures):
                t.bind_to_image(unit, read=True, write=False)
                program[f"u{unit}"].value = unit
            fbo.use()
            ctx.disable(moderngl.DEPTH_TEST | moderngl.BLEND | moderngl.CULL_FACE)
            vao.render(moderngl.TRIANGLES, vertices=3)
        ctx.finish()

    return draw


def camera_for(name: str, scene, size):
    """``interior``: the README's camera (toolkit.CAMERAS["sponza"]); ``auto``: the CLI's."""
    from obscurances.api import frame_camera

    if name == "interior":
        return CAMERAS["sponza"].camera(scene.bounds)
    return frame_camera(scene, size).with_clip_planes(scene.bounds)


def clock(ctx, timer: str):
    """The timing core's measure of one callable for ``timer``: "wall" (wall clock), "cpu"
    (this process's CPU time, every thread), "gpu" (a GL timer query)."""
    if timer == "gpu":
        query = ctx.query(time=True)
        return lambda draw: query_ms(ctx, draw, query)
    return cpu_ms if timer == "cpu" else wall_ms


def setup_camera(renderer, settings, camera, size, timer: str = "wall") -> dict:
    """Everything one camera's rounds time: the frame, each lap's floor, the depth-only draw."""
    ctx, programs = renderer.ctx, {}
    measure = clock(ctx, timer)

    def passes() -> dict:
        renderer.render(camera, settings, size, timing=True, keep_bands=False, timer=timer)
        return dict(renderer.timings_ms)

    def frame() -> None:
        renderer.render(camera, settings, size, timing=False, keep_bands=False)
        ctx.finish()

    laps = record_draws(renderer, passes)
    floors = {name: floor_draws(ctx, programs, draws) for name, draws in laps if draws}
    depth = depth_only_draw(renderer, camera, size, measure)
    warm_up(passes, 0.2)
    for f in floors.values():
        f()
    depth()
    return {"passes": passes, "frame": frame, "floors": floors, "depth": depth, "clock": measure}


def one_round(case: dict, frames: int, samples: dict) -> None:
    """``frames`` of each measurement of one camera, appended to ``samples``."""
    for _ in range(frames):
        for name, ms in case["passes"]().items():
            samples.setdefault("pass", {}).setdefault(name, []).append(ms)
        for name, floor in case["floors"].items():
            samples.setdefault("floor", {}).setdefault(name, []).append(case["clock"](floor))
        samples.setdefault("depth_only", []).append(case["depth"]())
        samples.setdefault("frame", []).append(case["clock"](case["frame"]))


def _median(v) -> float:
    return round(statistics.median(v), 3)


def summarise(samples: dict) -> dict:
    """Medians, and per pass its floor, its ratio to it and the time above it."""
    passes = {k: _median(v) for k, v in samples["pass"].items()}
    floors = {k: _median(v) for k, v in samples["floor"].items()}
    depth = _median(samples["depth_only"])
    frame = _median(samples["frame"])
    rows = {}
    for name, ms in passes.items():
        floor = depth if name == "gbuffer" else floors.get(name)
        rows[name] = {
            "ms": ms,
            "floor_ms": floor,
            "floor_kind": "depth-only" if name == "gbuffer" else "bandwidth",
            "ratio": round(ms / floor, 3) if floor else None,
            "above_floor_ms": round(ms - floor, 3) if floor is not None else None,
        }
    lap_sum = round(sum(passes.values()), 3)
    return {
        "passes": rows,
        "depth_only_ms": depth,
        "frame_ms": frame,
        "lap_sum_ms": lap_sum,
        "frame_over_depth_only": round(frame / depth, 3),
        "lap_sum_over_depth_only": round(lap_sum / depth, 3),
        "floors_sum_ms": round(sum(floors.values()) + depth, 3),
        "samples": samples,
    }


def run(args) -> dict:
    from obscurances import Renderer, SSOSettings
    from obscurances.loaders import load_scene

    settings = SSOSettings().validate()
    scene = load_scene(str(args.model))
    renderer = Renderer()
    renderer.set_scene(scene)
    size = args.size
    result = {
        "what": "per pass: its time (Renderer.render(timing=True) laps), its bandwidth floor (the "
        "same draws with a load-and-store shader), the G-buffer's depth-only floor; the frame "
        "drawn as an application draws it; medians, interleaved per round",
        "command": " ".join(["python", *[shown(a) if "/" in a else a for a in sys.argv]]),
        "started": datetime.datetime.now().isoformat(timespec="seconds"),
        "machine": machine(),
        "git": git_state(),
        "gl_renderer": renderer.ctx.info["GL_RENDERER"],
        "gl_version": renderer.ctx.info["GL_VERSION"],
        "model": shown(args.model),
        "triangles": scene.triangle_count,
        "size": list(size),
        "timer": args.timer,
        "rounds": args.rounds,
        "frames_per_round": args.frames,
        "settings": json.loads(settings.to_json()),
        "cameras": {},
    }
    cases = {
        c: setup_camera(renderer, settings, camera_for(c, scene, size), size, args.timer)
        for c in args.cameras
    }
    for case in cases.values():
        warm_up(case["frame"], args.warmup)
    samples: dict = {c: {} for c in cases}
    t0 = time.perf_counter()
    for _ in range(args.rounds):
        for c, case in cases.items():
            one_round(case, args.frames, samples[c])
    for c in cases:
        result["cameras"][c] = summarise(samples[c])
    result["wall_s"] = round(time.perf_counter() - t0, 1)
    result["machine"]["loadavg_end"] = loadavg()
    renderer.release()
    return result


def add_frame_arguments(p: argparse.ArgumentParser, rounds: int, json: Path | None) -> None:
    """The flags of a Sponza frame measurement, this script's and ab_shaders.py's: --model,
    --size, --rounds, --frames (a round's, per configuration), --warmup (seconds), --json."""
    p.add_argument("--model", type=Path, default=SPONZA)
    p.add_argument("--size", type=parse_size, default=(800, 600))
    p.add_argument("--rounds", type=int, default=rounds)
    p.add_argument("--frames", type=int, default=2)
    p.add_argument("--warmup", type=float, default=1.0)
    p.add_argument("--json", type=Path, default=json)


def no_model(script: str, model: Path) -> int:
    """The one line for a missing ``--model``; the exit status 2."""
    print(f"{script}: no model at {shown(model)}: give --model PATH", file=sys.stderr)
    return 2


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    add_frame_arguments(p, rounds=7, json=OUT)
    p.add_argument("--cameras", type=lambda t: t.split(","), default=["interior", "auto"])
    p.add_argument(
        "--timer",
        choices=("wall", "cpu", "gpu"),
        default="wall",
        help="wall clock (a frame as an application waits for it), this process's CPU time (a "
        "shared machine), or GL timer queries (a GPU: benchmarks/gpu_targets.py)",
    )
    args = p.parse_args(argv)
    if not args.model.exists():
        return no_model("floors", args.model)
    result = run(args)
    args.json.parent.mkdir(parents=True, exist_ok=True)
    args.json.write_text(json.dumps(result, indent=1) + "\n")
    for c, r in result["cameras"].items():
        print(
            f"{c}: frame {r['frame_ms']:.1f} ms = {r['frame_over_depth_only']:.2f}x the depth-only "
            f"floor {r['depth_only_ms']:.1f} ms (laps sum {r['lap_sum_ms']:.1f} ms = "
            f"{r['lap_sum_over_depth_only']:.2f}x)"
        )
        for name, row in r["passes"].items():
            ratio = f"{row['ratio']:.2f}x" if row["ratio"] else "-"
            print(f"  {name:12s} {row['ms']:7.1f} ms  floor {row['floor_ms'] or 0:6.1f}  {ratio}")
    print(f"floors: wrote {shown(args.json)} in {result['wall_s']} s", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
