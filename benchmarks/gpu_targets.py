"""Issue 4, target 5: the target-1 bench on a GPU, at 800x600, 1920x1080 and 3840x2160.

    python benchmarks/gpu_targets.py [--model PATH_OR_SCENE] [--sizes 800x600,1920x1080,3840x2160]
        [--frames 200] [--warmup 2] [--json docs/bench/gpu_targets.json]

Runs ``obscurances bench`` (Crytek Sponza from the README's interior camera, default settings,
``--timer gpu``: GL timer queries per pass and around each frame) once per size and writes one
JSON with every result, the renderer string (the GPU named) and the machine; each size's line is
printed as it finishes. ``benchmarks/cost_model.py --write-doc`` puts it in docs/performance.md's
target table (aim: at least 1000 fps at 800x600). It runs on any GL 4.5 renderer; on llvmpipe
the timer queries do not time the rasterisation (use it there only to check the script).

On a lent device machine the model must travel with the working tree (``../shared`` does not):
copy it into a folder that ``.git/info/exclude`` ignores and name that folder in the call's
``carry``; never commit it.
"""

from __future__ import annotations

import argparse
import datetime
import json
import subprocess
import sys
from pathlib import Path

from _provenance import MODELS, git_state, loadavg, machine, shown_command

ROOT = Path(__file__).resolve().parents[1]
DEFAULT_MODEL = MODELS / "crytek-sponza" / "sponza.glb"
INTERIOR = ("--eye", "1150,180,-60", "--target", "-800,420,60", "--fov", "60")
SIZES = ("800x600", "1920x1080", "3840x2160")
TARGET_FPS = 1000.0  # issue 4, target 5, at 800x600
OUT = ROOT / "docs" / "bench" / "gpu_targets.json"


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--model", default=str(DEFAULT_MODEL), help="model path or built-in scene")
    p.add_argument("--sizes", default=",".join(SIZES))
    p.add_argument("--frames", type=int, default=200)
    p.add_argument("--warmup", type=float, default=2.0)
    p.add_argument("--json", type=Path, default=OUT)
    args = p.parse_args(argv)
    camera = INTERIOR if Path(args.model).suffix else ()
    result = {
        "what": "obscurances bench --timer gpu per size (issue 4, target 5)",
        "command": " ".join(["python", *sys.argv]),
        "started": datetime.datetime.now().isoformat(timespec="seconds"),
        "machine": machine(),
        "git": git_state(),
        "target_fps_800x600": TARGET_FPS,
        "cases": [],
    }
    for size in args.sizes.split(","):
        cmd = [
            sys.executable, "-m", "obscurances", "bench", args.model, *camera, "--size", size,
            "--frames", str(args.frames), "--warmup", f"{args.warmup:g}", "--timer", "gpu",
            "--json",
        ]  # fmt: skip
        proc = subprocess.run(cmd, capture_output=True, text=True, timeout=1800)
        if proc.returncode != 0:
            print(f"gpu_targets: {size}: {proc.stderr.strip()}", file=sys.stderr)
            return proc.returncode
        r = json.loads(proc.stdout)
        r["command"] = shown_command(["obscurances", *cmd[3:]])
        result["cases"].append(r)
        result["gl_renderer"] = r["gl_renderer"]
        print(
            f"gpu_targets: {size}: frame {r['frame_ms_median']:.3f} ms wall = {r['fps']:.1f} fps,"
            f" GPU time {r['frame_gpu_ms_median']:.3f} ms = {r['gpu_fps']:.1f} fps on "
            f"{r['gl_renderer']}",
            file=sys.stderr,
        )
    result["machine"]["loadavg_end"] = loadavg()
    args.json.parent.mkdir(parents=True, exist_ok=True)
    args.json.write_text(json.dumps(result, indent=1) + "\n")
    print(f"gpu_targets: wrote {args.json}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
