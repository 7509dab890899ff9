"""A shader change against the one before it, interleaved in one process (issue 21, step 2).

    python benchmarks/ab_shaders.py --base REV --name NAME [--model PATH] [--size 800x600]
        [--rounds 8] [--frames 2] [--warmup 1] [--json docs/bench/ab/NAME.json]

Two renderers on one scene and camera (Crytek Sponza, the README's interior camera, default
settings): A compiles every shader (or only those ``--files`` names) as commit ``REV`` has it
(``git archive``, through ``$OBSCURANCES_SHADER_DIR`` while its programs compile), B as the
working tree has it. Per round,
each takes one untimed frame and then ``--frames`` frames with a finish after every pass
(``Renderer.render(timing=True)``, laps in ``--timer``: by default the process's CPU time, which
the other work of a shared machine disturbs far less than the wall clock; each frame's wall time
is kept too), A first in even rounds and B first in odd ones; medians per pass over all rounds,
and per pass the median over rounds of the ratio within a round. Then both render one frame with
every map read back, and every map's largest difference between A and B is recorded (0
everywhere: the change is bit for bit).
"""

from __future__ import annotations

import argparse
import contextlib
import datetime
import io
import json
import os
import statistics
import subprocess
import sys
import tarfile
import tempfile
import time
from pathlib import Path

from floors import add_frame_arguments, camera_for, no_model
from toolkit import BENCH, ROOT, git_state, loadavg, machine, shown

from obscurances.timing import PASS_TIMERS, wall_ms, warm_up

OUT = BENCH / "ab"
SHADERS = "src/obscurances/shaders"


def extract_shaders(rev: str, folder: Path, files: list[str] | None = None) -> Path:
    """The shaders folder of commit ``rev``, written under ``folder``; with ``files``, only those
    shaders from ``rev`` and the rest as the package has them."""
    from importlib import resources

    from obscurances.gl import read_shader

    tar = subprocess.run(
        ["git", "archive", rev, SHADERS], cwd=ROOT, capture_output=True, check=True
    ).stdout
    with tarfile.open(fileobj=io.BytesIO(tar)) as t:
        t.extractall(folder, filter="data")
    out = folder / SHADERS
    if files:
        for f in resources.files("obscurances").joinpath("shaders").iterdir():
            if f.name not in files:
                (out / f.name).write_text(read_shader(f.name), encoding="utf-8")
    return out


@contextlib.contextmanager
def shader_dir(folder: Path | None):
    from obscurances.gl import SHADER_DIR_ENV

    old = os.environ.get(SHADER_DIR_ENV)
    if folder is not None:
        os.environ[SHADER_DIR_ENV] = str(folder)
    try:
        yield
    finally:
        if old is None:
            os.environ.pop(SHADER_DIR_ENV, None)
        else:
            os.environ[SHADER_DIR_ENV] = old


def renderer_with_shaders(folder: Path | None, scene):
    """A Renderer whose programs compile from ``folder`` (None: the package's shaders)."""
    from obscurances import Renderer
    from obscurances.gl import ProgramCache

    class Programs(ProgramCache):
        def get(self, *args, **kwargs):
            with shader_dir(folder):
                return super().get(*args, **kwargs)

    r = Renderer()
    programs = Programs(r.ctx)
    for p in [r.gbuffer, *r._image_pass_objects()]:
        p.programs = programs
    r.programs = programs
    r.set_scene(scene)
    return r


def map_differences(a, b, camera, settings, size) -> dict[str, float]:
    import numpy as np

    from obscurances.settings import BANDS

    maps = []
    for r in (a, b):
        r.render(camera, settings, size, keep_bands=True)
        maps.append(r.read_maps(settings))
    out = {}
    for name in (*BANDS, *(f"{b}_rgb" for b in BANDS), "obscurance", "obscurance_rgb", "final"):
        x, y = (np.asarray(getattr(m, name), np.float64) for m in maps)
        out[name] = float(np.abs(x - y).max())
    return out


def run(args) -> dict:
    from obscurances import SSOSettings
    from obscurances.loaders import load_scene

    settings = SSOSettings().validate()
    scene = load_scene(str(args.model))
    camera = camera_for("interior", scene, args.size)
    tmp = tempfile.TemporaryDirectory()
    base = extract_shaders(args.base, Path(tmp.name), args.files)
    variant = Path(args.variant) if args.variant else None
    renderers = {
        "A": renderer_with_shaders(base, scene),
        "B": renderer_with_shaders(variant, scene),
    }

    def frame(r):
        wall = wall_ms(
            lambda: r.render(
                camera, settings, args.size, timing=True, keep_bands=False, timer=args.timer
            )
        )
        return {**r.timings_ms, "frame_wall": wall}

    for r in renderers.values():
        warm_up(lambda r=r: frame(r), args.warmup)
    laps: dict[str, dict[str, list[float]]] = {"A": {}, "B": {}}
    t0 = time.perf_counter()
    for i in range(args.rounds):
        for key in ("A", "B") if i % 2 == 0 else ("B", "A"):
            frame(renderers[key])
            for _ in range(args.frames):
                for name, ms in frame(renderers[key]).items():
                    laps[key].setdefault(name, []).append(ms)
    wall = round(time.perf_counter() - t0, 1)
    med = {k: {n: round(statistics.median(v), 3) for n, v in d.items()} for k, d in laps.items()}
    for k in med:
        med[k]["frame"] = round(sum(v for n, v in med[k].items() if n != "frame_wall"), 3)
    diff = map_differences(renderers["A"], renderers["B"], camera, settings, args.size)
    for r in renderers.values():
        r.release()
    tmp.cleanup()
    return {
        "what": "A: shaders at --base, B: the working tree's; medians of Renderer.render("
        "timing=True) laps interleaved per round; frame = the sum of the medians",
        "name": args.name,
        "command": " ".join(["python", *[shown(a) if "/" in a else a for a in sys.argv]]),
        "started": datetime.datetime.now().isoformat(timespec="seconds"),
        "base": args.base,
        "base_files": args.files or "every shader",
        "variant": "working tree" if args.variant is None else "a trial folder",
        "machine": {**args.machine, "loadavg_end": loadavg()},
        "git": git_state(),
        "model": shown(args.model),
        "size": list(args.size),
        "rounds": args.rounds,
        "frames_per_round": args.frames,
        "wall_s": wall,
        "median_ms": med,
        "timer": args.timer,
        "round_ratio_median": round_ratios(laps, args.frames),
        "ratio_b_over_a": {
            n: round(med["B"][n] / med["A"][n], 3) for n in med["A"] if n in med["B"]
        },
        "max_abs_difference": diff,
        "bit_identical": all(v == 0.0 for v in diff.values()),
        "laps": laps,
    }


def round_ratios(laps: dict, frames: int) -> dict[str, float]:
    """Per pass, the median over rounds of B's median lap over A's in the same round: what a
    slow spell of a shared machine, falling on both in one round, leaves out."""
    out = {}
    for name, a in laps["A"].items():
        b = laps["B"].get(name)
        if b is None:
            continue
        per = [
            statistics.median(b[i : i + frames]) / statistics.median(a[i : i + frames])
            for i in range(0, min(len(a), len(b)), frames)
        ]
        out[name] = round(statistics.median(per), 3)
    return out


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--base", required=True, help="the commit whose shaders are A")
    p.add_argument("--name", required=True, help="what the change is (the JSON's file name)")
    add_frame_arguments(p, rounds=8, json=None)
    p.add_argument(
        "--files",
        type=lambda t: t.split(","),
        default=None,
        help="only these shaders from --base (the rest as the tree has them)",
    )
    p.add_argument("--timer", choices=PASS_TIMERS[::2], default="cpu", help="laps' clock")
    p.add_argument("--variant", help="B's shaders from this folder (a trial), not the tree's")
    args = p.parse_args(argv)
    if not args.model.exists():
        return no_model("ab_shaders", args.model)
    args.machine = machine()  # with the load at the start
    result = run(args)
    out = args.json or OUT / f"{args.name}.json"
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(result, indent=1) + "\n")
    a, b = result["median_ms"]["A"], result["median_ms"]["B"]
    for n in a:
        print(
            f"  {n:12s} A {a[n]:7.1f}  B {b.get(n, float('nan')):7.1f}  "
            f"B/A {result['ratio_b_over_a'].get(n, 0):.3f}  "
            f"per round {result['round_ratio_median'].get(n, 0):.3f}"
        )
    print(f"bit-identical: {result['bit_identical']}  {result['max_abs_difference']}")
    print(f"ab_shaders: wrote {shown(out)} in {result['wall_s']} s", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
