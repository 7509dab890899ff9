"""The frame on a GPU, in one command (issues 4 and 21): the suite, then the bench at 800x600,
1920x1080 and 3840x2160, then every pass against its floor, all with GL timer queries.

    python benchmarks/gpu_targets.py [--suite] [--model PATH_OR_SCENE]
        [--sizes 800x600,1920x1080,3840x2160] [--frames 200] [--warmup 2]
        [--json docs/bench/gpu_targets.json] [--floors-json docs/bench/floors_gpu.json]

1. ``--suite``: ``python -m pytest -q -x -p no:cacheprovider`` first (the tests on this GL: the
   GPU against the NumPy twins, the goldens); a failure stops the run with its exit status.
2. ``obscurances bench`` (Crytek Sponza from the README's interior camera, default settings,
   ``--timer gpu``: GL timer queries per pass and around each frame) once per size; the aim is
   at least 1000 fps at 800x600 (TARGET_FPS).
3. ``benchmarks/floors.py --timer gpu`` at 800x600: every image pass beside its bandwidth floor
   and the G-buffer beside its depth-only floor, so the passes that are compute-bound on a GPU
   are named as they are on llvmpipe (whichever passes the renderer draws today: the floors
   replay the frame's own draws).

One JSON with every result, the renderer string (the GPU named) and the machine; each size's line
is printed as it finishes. ``benchmarks/performance_doc.py`` puts it in docs/performance.md. It
runs on any GL 4.5 renderer; on llvmpipe the timer queries do not time the rasterisation (use it
there only to check the script).

On a lent device machine the model must travel with the working tree (``../shared`` does not):
copy it into a folder that ``.git/info/exclude`` ignores, name that folder in the call's
``carry`` and pass ``--model`` (or set $OBSCURANCES_MODELS); never commit it.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
from pathlib import Path

from toolkit import (
    BENCH,
    CAMERAS,
    ROOT,
    SPONZA,
    finished,
    provenance,
    shown,
    shown_command,
    write_json,
)

SIZES = ("800x600", "1920x1080", "3840x2160")
TARGET_FPS = 1000.0  # issue 4, target 5, at 800x600
OUT = BENCH / "gpu_targets.json"
FLOORS_OUT = BENCH / "floors_gpu.json"


def run_suite() -> dict:
    """The test suite on this machine's GL; its last line and exit status."""
    cmd = [sys.executable, "-m", "pytest", "-q", "-x", "-p", "no:cacheprovider"]
    proc = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=3600)
    lines = proc.stdout.strip().splitlines()
    return {"command": "python -m pytest -q -x -p no:cacheprovider", "rc": proc.returncode,
            "summary": lines[-1] if lines else proc.stderr.strip()[-300:]}  # fmt: skip


def run_bench(model: str, size: str, frames: int, warmup: float) -> dict:
    camera = CAMERAS["sponza"].flags() if Path(model).suffix else []  # the README camera
    cmd = [
        sys.executable, "-m", "obscurances", "bench", model, *camera, "--size", size,
        "--frames", str(frames), "--warmup", f"{warmup:g}", "--timer", "gpu", "--json",
    ]  # fmt: skip
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=1800)
    if proc.returncode != 0:
        return {"size": size, "rc": proc.returncode, "error": proc.stderr.strip()[-500:]}
    r = json.loads(proc.stdout)
    r["command"] = shown_command(["obscurances", *cmd[3:]])
    return r


def run_floors(model: str, out: Path) -> dict:
    cmd = [
        sys.executable, str(ROOT / "benchmarks" / "floors.py"), "--model", model,
        "--timer", "gpu", "--rounds", "9", "--frames", "5", "--json", str(out),
    ]  # fmt: skip
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=1800)
    return {"command": shown_command(["python", *cmd[1:]]), "rc": proc.returncode,
            "json": shown(out), "printed": proc.stdout.strip().splitlines()[:2]}  # fmt: skip


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--suite", action="store_true", help="run the test suite first")
    p.add_argument("--model", default=str(SPONZA), help="model path or built-in scene")
    p.add_argument("--sizes", default=",".join(SIZES))
    p.add_argument("--frames", type=int, default=200)
    p.add_argument("--warmup", type=float, default=2.0)
    p.add_argument("--json", type=Path, default=OUT)
    p.add_argument("--floors-json", type=Path, default=FLOORS_OUT)
    args = p.parse_args(argv)
    result = provenance(
        what="the suite, obscurances bench --timer gpu per size and floors.py --timer gpu "
        "(issues 4 and 21)",
        target_fps_800x600=TARGET_FPS,
        cases=[],
    )
    result["started"] = result.pop("date")  # the key performance_doc.py reads
    if args.suite:
        result["suite"] = run_suite()
        print(f"gpu_targets: suite: {result['suite']['summary']}", file=sys.stderr)
        if result["suite"]["rc"] != 0:
            return result["suite"]["rc"]
    for size in args.sizes.split(","):
        r = run_bench(args.model, size, args.frames, args.warmup)
        if "error" in r:
            print(f"gpu_targets: {size}: {r['error']}", file=sys.stderr)
            return r["rc"]
        result["cases"].append(r)
        result["gl_renderer"] = r["gl_renderer"]
        print(
            f"gpu_targets: {size}: frame {r['frame_ms_median']:.3f} ms wall = {r['fps']:.1f} fps,"
            f" GPU time {r['frame_gpu_ms_median']:.3f} ms = {r['gpu_fps']:.1f} fps on "
            f"{r['gl_renderer']}",
            file=sys.stderr,
        )
    if Path(args.model).suffix:
        result["floors"] = run_floors(args.model, args.floors_json)
        print(f"gpu_targets: floors: {result['floors']['printed']}", file=sys.stderr)
    write_json(args.json, finished(result))
    print(f"gpu_targets: wrote {shown(args.json)}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
