"""Cost model: milliseconds per pass against resolution and triangles, peak memory per case.

    python benchmarks/cost_model.py [--rounds 5] [--frames 3] [--warmup 1]
        [--sizes 400x300,800x600,1280x720,1920x1080] [--triangles 100000,400000,1600000]
        [--model PATH] [--json docs/bench/cost_model.json] [--plot docs/img/perf_cost_model.png]
        [--no-memory] [--no-bench] [--write-doc]
    python benchmarks/cost_model.py --write-doc-only     # regenerate docs/performance.md

Cases (default settings: three bands with colour bleeding, ``keep_bands=False``):

* resolution: the built-in ``default`` scene (auto-framed camera) and Crytek Sponza (the README's
  interior camera) at every ``--sizes``;
* triangles: the built-in ``city`` at every ``--triangles`` (``builtin.make('city', triangles=N)``,
  auto-framed) at 800x600;
* vertex probes: every scene above with its 800x600 camera drawn into an 8x6 target (same aspect,
  same frustum): the G-buffer pass there is vertex and set-up work with almost no pixels.

Timing: ``Renderer.render(timing=True)`` (wall clock per pass, each closed by ``ctx.finish()``,
as ``obscurances bench`` does), one renderer per scene, interleaved over all cases round by
round (one untimed frame after each switch, then ``--frames`` timed ones), after ``--warmup``
seconds per case. Medians over all rounds.

Memory: every case again in a fresh subprocess (``--memory-case``), which reports VmHWM/VmRSS from
``/proc/self/status`` and ``ru_maxrss`` after import, after loading the scene and after rendering,
plus the GPU-side bytes of the renderer's textures, renderbuffers and buffers computed from their
sizes and formats (on llvmpipe those live in the same process memory).

Target 1 of issue 4 is also measured literally, with ``obscurances bench`` (``--no-bench`` skips).
``--write-doc`` then regenerates ``docs/performance.md`` (``benchmarks/performance_doc.py``,
from every record under docs/bench/): no number in it is typed by hand. ``write_doc`` is
re-exported here for ``bench_peers.py --write-doc``.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
from pathlib import Path

from cost_memory import _proc_status, gpu_bytes
from floors import depth_only_draw
from performance_doc import write_doc
from toolkit import (
    BENCH,
    CAMERAS,
    IMG,
    ROOT,
    SPONZA,
    View,
    figure,
    loadavg,
    provenance,
    save_figure,
    shown,
    shown_command,
    write_json,
)

from obscurances.parsing import parse_size
from obscurances.timing import medians, summary, wall_ms, warm_up

SIZES = ((400, 300), (800, 600), (1280, 720), (1920, 1080))
TRIANGLES = (100_000, 400_000, 1_600_000)
PROBE = (8, 6)
TRIANGLE_SIZE = (800, 600)
TARGET_FPS = 15.0  # issue 4, target 1
TARGET_RATIO = 10.0  # issue 4, target 3
COST_JSON = BENCH / "cost_model.json"
PLOT = IMG / "perf_cost_model.png"


def _sizes(text: str) -> tuple[tuple[int, int], ...]:
    return tuple(parse_size(t) for t in text.split(","))


def _ints(text: str) -> tuple[int, ...]:
    return tuple(
        int(float(t.lower().replace("k", "e3").replace("m", "e6"))) for t in text.split(",")
    )


# ------------------------------------------------------------------------------------------------
def scene_specs(args) -> dict[str, dict]:
    specs = {"default": {"kind": "builtin", "name": "default", "triangles": None, "camera": None}}
    if args.model and Path(args.model).exists():
        specs["sponza"] = {
            "kind": "model",
            "path": shown(args.model),
            "camera": CAMERAS["sponza"]._asdict(),
        }
    for n in args.triangles:
        specs[f"city_{n}"] = {"kind": "builtin", "name": "city", "triangles": n, "camera": None}
    return specs


def load(spec: dict):
    from obscurances import builtin
    from obscurances.loaders import load_scene

    if spec["kind"] == "model":
        return load_scene(os.path.join(ROOT, spec["path"]))  # relative to the repository
    return builtin.make(spec["name"], triangles=spec["triangles"])


def camera_for(spec: dict, scene, size):
    from obscurances.api import frame_camera

    if spec["camera"]:  # a View's fields (the README camera of toolkit.CAMERAS)
        return View(**spec["camera"]).camera(scene.bounds)
    return frame_camera(scene, size).with_clip_planes(scene.bounds)


def _case(scene: str, size, sweep: str, camera_size, tag: str = "") -> dict:
    return {"id": f"{scene}@{tag}{size[0]}x{size[1]}", "scene": scene, "size": size,
            "sweep": sweep, "camera_size": camera_size}  # fmt: skip


def cases(args, specs) -> list[dict]:
    """The resolution sweep (default, Sponza), the triangle sweep (city) and a probe per scene."""
    out = [_case(s, z, "resolution", z) for s in ("default", "sponza") if s in specs
           for z in args.sizes]  # fmt: skip
    out += [_case(f"city_{n}", TRIANGLE_SIZE, "triangles", TRIANGLE_SIZE) for n in args.triangles]
    return out + [_case(s, PROBE, "probe", TRIANGLE_SIZE, "probe") for s in specs]


def memory_case(case_json: str) -> None:
    """Child process: one case, fresh; prints one JSON line."""
    case = json.loads(case_json)
    from obscurances import Renderer, SSOSettings

    mem = {"after_import": _proc_status()}
    scene = load(case["spec"])
    mem["after_load"] = _proc_status()
    settings = SSOSettings()
    cam = camera_for(case["spec"], scene, tuple(case["camera_size"]))
    r = Renderer()
    r.set_scene(scene)
    for _ in range(3):
        r.render(cam, settings, tuple(case["size"]), timing=True, keep_bands=False)
    mem["after_render"] = _proc_status()
    print(json.dumps({"memory": mem, "gpu_bytes": gpu_bytes(r), "triangles": scene.triangle_count}))


def _child(words: list[str], timeout: float, whole: bool = False) -> tuple[dict | None, str]:
    """A child process's stdout as JSON (its last line; all of it where ``whole``), or None and
    its stderr (the last line; all of it where ``whole``)."""
    p = subprocess.run([sys.executable, *words], capture_output=True, text=True, timeout=timeout)
    if p.returncode != 0:
        last = (p.stderr.strip().splitlines() or [f"rc {p.returncode}"])[-1]
        return None, p.stderr.strip() if whole else last
    return json.loads(p.stdout if whole else p.stdout.strip().splitlines()[-1]), ""


def run_memory(case: dict, spec: dict) -> dict:
    arg = json.dumps({"spec": spec, "size": case["size"], "camera_size": case["camera_size"]})
    out, err = _child([str(Path(__file__).resolve()), "--memory-case", arg], 900)
    return {"error": [err]} if out is None else out


def run_bench(model: Path, frames: int) -> dict:
    flags = [str(model), *CAMERAS["sponza"].flags(), "--frames", str(frames), "--json"]
    out, err = _child(["-m", "obscurances", "bench", *flags], 1800, whole=True)
    head = {"command": shown_command(["obscurances", "bench", *flags])}
    if out is None:
        return {**head, "error": err}
    return {**head, "result": out, "loadavg_end": loadavg()}


FLOOR_CASE = "sponza@800x600"


def fit_line(xs, ys) -> tuple[float, float]:
    """Least-squares y = a + b x."""
    n = len(xs)
    mx, my = sum(xs) / n, sum(ys) / n
    sxx = sum((x - mx) ** 2 for x in xs)
    b = sum((x - mx) * (y - my) for x, y in zip(xs, ys, strict=True)) / sxx if sxx else 0.0
    return my - b * mx, b


def _head(args) -> dict:
    head = provenance(
        what="ms per pass: medians of Renderer.render(timing=True).timings_ms (wall clock per "
        "pass closed by ctx.finish()), interleaved over all cases",
        rounds=args.rounds,
        frames_per_round=args.frames,
        warmup_s=args.warmup,
        probe_size=list(PROBE),
        targets={"fps": TARGET_FPS, "ratio": TARGET_RATIO},
        scenes={},
        cases={},
    )
    head["started"] = head.pop("date")  # the key performance_doc.py reads
    head["machine"]["LP_NUM_THREADS"] = os.environ.get("LP_NUM_THREADS")
    return head


def _load_scenes(specs: dict, result: dict) -> tuple[dict, dict]:
    """Every scene loaded, with one renderer each."""
    from obscurances import Renderer

    scenes, renderers = {}, {}
    for name, spec in specs.items():
        t = time.perf_counter()
        scenes[name] = load(spec)
        renderers[name] = Renderer()
        renderers[name].set_scene(scenes[name])
        result["scenes"][name] = {
            "spec": spec,
            "triangles": scenes[name].triangle_count,
            "diagonal": scenes[name].diagonal,
            "load_s": round(time.perf_counter() - t, 2),
        }
        print(
            f"cost_model: loaded {name} ({scenes[name].triangle_count:,} triangles)",
            file=sys.stderr,
        )
    return scenes, renderers


def _warm_cases(args, all_cases, frame, scenes, cams, result) -> list[str]:
    """Every case warmed up and entered in ``result``; the passes any case timed, in order."""
    passes: list[str] = []
    for c in all_cases:
        n = warm_up(lambda c=c: frame(c), args.warmup)
        passes += [p for p in frame(c) if p not in passes]
        cam = cams[c["id"]]
        result["cases"][c["id"]] = {
            "scene": c["scene"],
            "sweep": c["sweep"],
            "size": list(c["size"]),
            "triangles": scenes[c["scene"]].triangle_count,
            "warmup_frames": n,
            "camera": {
                "eye": list(cam.eye),
                "target": list(cam.target),
                "fov": cam.fov,
                "near": cam.near,
                "far": cam.far,
            },
            "frame_ms": [],
        }
    for e in result["cases"].values():
        e["laps"] = {p: [] for p in passes}
    return passes


def _rounds(args, all_cases, frame, passes, scenes, floor_draw, result, t0) -> tuple[list, dict]:
    """The interleaved rounds: every case's laps, the depth-only floor after its case, and the
    scene's diagonal (CPU work the renderer repeats every frame)."""
    floor_ms, diag_ms = [], {s: [] for s in scenes}
    for r in range(args.rounds):
        for c in all_cases:
            frame(c)  # settle after the switch
            e = result["cases"][c["id"]]
            for _ in range(args.frames):
                laps = frame(c)
                for p in passes:
                    e["laps"][p].append(round(laps.get(p, 0.0), 3))
                e["frame_ms"].append(round(sum(laps.values()), 3))
            if floor_draw is not None and c["id"] == FLOOR_CASE:  # right after its case
                floor_ms += [round(floor_draw(), 3) for _ in range(args.frames)]
        for s, sc in scenes.items():
            diag_ms[s].append(wall_ms(lambda sc=sc: sc.diagonal))
        print(
            f"cost_model: round {r + 1}/{args.rounds} done "
            f"({time.perf_counter() - t0:.0f} s, load {loadavg()})",
            file=sys.stderr,
        )
    return floor_ms, diag_ms


def _summarise(result: dict, floor_ms: list, diag_ms: dict) -> None:
    for e in result["cases"].values():
        e["pass_ms_median"] = medians(e["laps"])
        frames = summary(e["frame_ms"])
        e["frame_ms_median"] = frames["median"]
        e["frame_ms_min"] = frames["min"]
        e["frame_ms_max"] = frames["max"]
        e["fps"] = round(1000.0 / e["frame_ms_median"], 3)
    if floor_ms:
        result["floor"] = {
            "case": FLOOR_CASE,
            "what": "the case's scene and camera drawn into a depth buffer alone (no colour "
            "target, an empty fragment shader), timed right after the case in every round",
            "depth_only_ms": floor_ms,
            "depth_only_ms_median": summary(floor_ms)["median"],
        }
    for s, v in diag_ms.items():
        result["scenes"][s]["scene_diagonal_property_ms_median"] = summary(v)["median"]


def _fits(result: dict, passes: list[str]) -> dict:
    """Per pass, ms = a + b * megapixels over the resolution sweep; G-buffer vs triangles."""
    fits = {}
    for s in ("default", "sponza"):
        rows = [
            e for e in result["cases"].values() if e["scene"] == s and e["sweep"] == "resolution"
        ]
        if len(rows) >= 2:
            mp = [e["size"][0] * e["size"][1] / 1e6 for e in rows]
            fits[s] = {}
            for p in (*passes, "frame"):
                ys = [
                    e["frame_ms_median"] if p == "frame" else e["pass_ms_median"][p] for e in rows
                ]
                a, b = fit_line(mp, ys)
                fits[s][p] = {"fixed_ms": round(a, 3), "ms_per_megapixel": round(b, 3)}
    tri = [e for e in result["cases"].values() if e["sweep"] == "triangles"]
    probes = {e["scene"]: e for e in result["cases"].values() if e["sweep"] == "probe"}
    if len(tri) >= 2:
        mt = [e["triangles"] / 1e6 for e in tri]
        a, b = fit_line(mt, [e["pass_ms_median"]["gbuffer"] for e in tri])
        fits["city_gbuffer"] = {"fixed_ms": round(a, 3), "ms_per_million_triangles": round(b, 3)}
        pr = [probes[e["scene"]]["pass_ms_median"]["gbuffer"] for e in tri if e["scene"] in probes]
        if len(pr) == len(tri):
            a, b = fit_line(mt, pr)
            fits["city_probe_gbuffer"] = {
                "fixed_ms": round(a, 3),
                "ms_per_million_triangles": round(b, 3),
            }
    return fits


def run(args) -> dict:
    from obscurances import SSOSettings

    t0 = time.perf_counter()
    specs = scene_specs(args)
    all_cases = cases(args, specs)
    settings = SSOSettings().validate()
    result = _head(args)
    scenes, renderers = _load_scenes(specs, result)
    r0 = next(iter(renderers.values()))
    result["gl_renderer"] = r0.ctx.info["GL_RENDERER"]
    result["gl_version"] = r0.ctx.info["GL_VERSION"]
    result["settings"] = json.loads(settings.to_json())
    cams = {
        c["id"]: camera_for(specs[c["scene"]], scenes[c["scene"]], c["camera_size"])
        for c in all_cases
    }

    def frame(c):
        r = renderers[c["scene"]]
        r.render(cams[c["id"]], settings, c["size"], timing=True, keep_bands=False)
        return dict(r.timings_ms)

    passes = _warm_cases(args, all_cases, frame, scenes, cams, result)
    result["passes"] = passes
    floor_draw = None
    if FLOOR_CASE in result["cases"]:
        fc = next(c for c in all_cases if c["id"] == FLOOR_CASE)
        frame(fc)  # the G-buffer pass has uploaded the scene
        floor_draw = depth_only_draw(renderers[fc["scene"]], cams[FLOOR_CASE], fc["size"])
        floor_draw()
    floor_ms, diag_ms = _rounds(args, all_cases, frame, passes, scenes, floor_draw, result, t0)
    _summarise(result, floor_ms, diag_ms)
    for rd in renderers.values():
        rd.release()
    result["machine"]["loadavg_after_timing"] = loadavg()
    result["fits"] = _fits(result, passes)
    if not args.no_memory:
        for c in all_cases:
            if c["sweep"] != "probe":
                result["cases"][c["id"]]["memory"] = run_memory(c, specs[c["scene"]])
                print(f"cost_model: memory {c['id']} done", file=sys.stderr)
    if not args.no_bench and "sponza" in specs:
        result["target1_bench"] = run_bench(Path(args.model), args.bench_frames)
        print("cost_model: obscurances bench done", file=sys.stderr)
    result["machine"]["loadavg_end"] = loadavg()
    result["wall_s"] = round(time.perf_counter() - t0, 1)
    return result


# ------------------------------------------------------------------------------------------------
def _panel(ax, rows: list[dict], passes: list[str], probes: dict, sweep: str) -> None:
    """One sweep's stacked bars of ms per pass, with the G-buffer of its vertex probes."""
    from matplotlib import colormaps

    if sweep == "resolution":
        labels = [f"{e['size'][0]}x{e['size'][1]}" for e in rows]
    else:
        labels = [f"{e['triangles'] / 1e3:,.0f}K" for e in rows]
    bottom = [0.0] * len(rows)
    for p, colour in zip(passes, colormaps["tab20"].colors, strict=False):
        vals = [e["pass_ms_median"][p] for e in rows]
        ax.bar(labels, vals, bottom=bottom, color=colour, label=p)
        bottom = [b + v for b, v in zip(bottom, vals, strict=True)]
    if all(e["scene"] in probes for e in rows):
        pv = [probes[e["scene"]]["pass_ms_median"]["gbuffer"] for e in rows]
        probe = f"G-buffer at {PROBE[0]}x{PROBE[1]} (vertex+setup)"
        ax.scatter(labels, pv, marker="_", s=900, color="black", zorder=3, label=probe)
    ax.set_ylabel("ms per frame (median per pass, stacked)")
    ax.grid(axis="y", alpha=0.3)


def plot(result: dict, path: Path) -> None:
    """The cost model's figure: a panel per sweep (default and Sponza against resolution, city
    against triangles)."""
    cases = list(result["cases"].values())
    probes = {e["scene"]: e for e in cases if e["sweep"] == "probe"}
    groups = [("default", "resolution"), ("sponza", "resolution"), (None, "triangles")]
    panels = [
        (scene, sweep, rows)
        for scene, sweep in groups
        if (rows := [e for e in cases if e["sweep"] == sweep and scene in (None, e["scene"])])
    ]
    fig = figure(5.2 * len(panels), 4.4, dpi=110)
    axes = fig.subplots(1, len(panels), squeeze=False)[0]
    for ax, (scene, sweep, rows) in zip(axes, panels, strict=True):
        _panel(ax, rows, result["passes"], probes, sweep)
        if sweep == "resolution":
            ax.set_title(f"{scene} ({rows[0]['triangles']:,} triangles) vs resolution", fontsize=10)
        else:
            ax.set_title(
                f"city vs triangles at {rows[0]['size'][0]}x{rows[0]['size'][1]}", fontsize=10
            )
    axes[0].legend(fontsize=7, loc="upper left", markerscale=0.3)
    title = f"obscurances cost model on {result['gl_renderer']}, default settings"
    fig.suptitle(title, fontsize=10)
    save_figure(fig, path)


# ------------------------------------------------------------------------------------------------
def parse_args(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--rounds", type=int, default=5)
    p.add_argument("--frames", type=int, default=3)
    p.add_argument("--warmup", type=float, default=1.0)
    p.add_argument("--sizes", type=_sizes, default=SIZES)
    p.add_argument("--triangles", type=_ints, default=TRIANGLES)
    p.add_argument("--model", type=Path, default=SPONZA)
    p.add_argument("--json", type=Path, default=COST_JSON)
    p.add_argument("--plot", type=Path, default=PLOT)
    p.add_argument("--no-memory", action="store_true")
    p.add_argument("--no-bench", action="store_true")
    p.add_argument("--bench-frames", type=int, default=30, help="obscurances bench --frames")
    p.add_argument("--write-doc", action="store_true")
    p.add_argument("--write-doc-only", action="store_true")
    p.add_argument("--memory-case", help=argparse.SUPPRESS)
    return p.parse_args(argv)


def main(argv=None) -> int:
    args = parse_args(argv)
    if args.memory_case:
        memory_case(args.memory_case)
        return 0
    if args.write_doc_only:
        write_doc()
        return 0
    result = run(args)
    write_json(args.json, result)
    plot(result, args.plot)
    for cid, e in result["cases"].items():
        print(
            f"{cid:28s} frame {e['frame_ms_median']:8.1f} ms  "
            + " ".join(f"{p} {v:.1f}" for p, v in e["pass_ms_median"].items())
        )
    print(f"cost_model: wrote {args.json} and {args.plot} in {result['wall_s']} s")
    if args.write_doc:
        write_doc(cost_path=args.json)
    return 0


if __name__ == "__main__":
    sys.exit(main())
