"""The viewer's still view: a window frame that redraws the maps against one that shows them
again (issue 21, lever b; ``Viewer._still_key``), interleaved in one process.

    python benchmarks/viewer_still.py [--model PATH] [--size 800x600] [--rounds 4]
        [--frames 2] [--json docs/bench/viewer_still.json]

One real window (GLFW under ``$DISPLAY``; without one, a private Xvfb), Crytek Sponza at the
README's interior camera, the viewer's own settings (``SSOSettings(temporal=True)``), the panel
hidden. The view first draws until its history is full (``temporal_frames`` frames: from then on
the viewer stops redrawing a still view). Per round, A: ``--frames`` window frames each forced to
redraw (what every frame cost before the change), B: ``--frames`` window frames as the viewer
now runs them; A first in even rounds, B in odd ones; each frame's wall clock
(``obscurances.timing.wall_ms`` around ``Viewer._frame``: events, maps, the view pass, swap).
What B measures is a still view only: any change of camera, settings, size or scene redraws, at
A's cost. Standard library at import (performance_doc.py imports :func:`section`).
"""

from __future__ import annotations

import argparse
import contextlib
import os
import select
import shutil
import statistics
import subprocess
import sys
import time
from pathlib import Path

from toolkit import BENCH, MODELS, finished, provenance, shown, write_json

DEFAULT_MODEL = MODELS / "crytek-sponza" / "sponza.glb"
JSON = BENCH / "viewer_still.json"


@contextlib.contextmanager
def a_display():
    """``$DISPLAY`` as it is, or a private Xvfb's for the measurement's length."""
    if os.environ.get("DISPLAY"):
        yield os.environ["DISPLAY"]
        return
    xvfb = shutil.which("Xvfb")
    if xvfb is None:
        raise SystemExit("viewer_still: no $DISPLAY and no Xvfb: apt-get install xvfb")
    r, w = os.pipe()
    args = [xvfb, "-displayfd", str(w), "-screen", "0", "1280x1024x24", "-nolisten", "tcp"]
    proc = subprocess.Popen(args, pass_fds=(w,), stderr=subprocess.DEVNULL)
    os.close(w)
    text, end = "", time.monotonic() + 30
    while not text.endswith("\n") and time.monotonic() < end and proc.poll() is None:
        if select.select([r], [], [], 0.5)[0]:
            text += os.read(r, 32).decode() or "\n"
    try:
        if not text.strip().isdigit():
            raise SystemExit("viewer_still: Xvfb did not start within 30 s")
        os.environ["DISPLAY"] = f":{text.strip()}"
        yield os.environ["DISPLAY"]
    finally:
        os.environ.pop("DISPLAY", None)
        proc.terminate()
        proc.wait(10)
        os.close(r)


def measure(args) -> dict:
    from floors import camera_for

    from obscurances.loaders import load_scene
    from obscurances.settings import SSOSettings
    from obscurances.timing import wall_ms
    from obscurances.viewer import Viewer

    scene = load_scene(str(args.model))
    settings = SSOSettings(temporal=True)  # the viewer's own defaults (Viewer.defaults)
    camera = camera_for("interior", scene, args.size)
    v = Viewer(scene, camera, settings, size=args.size, hide_ui=True)
    try:
        drawn = 0
        while v._drawn is None or not v._converged():
            v._frame()
            drawn += 1
        ms: dict[str, list[float]] = {"A": [], "B": []}

        def redrawn():
            v._drawn = None  # the key of the last drawn frame forgotten: this frame redraws
            v._frame()

        for i in range(args.rounds):
            for name in "AB" if i % 2 == 0 else "BA":
                for _ in range(args.frames):
                    ms[name].append(wall_ms(redrawn if name == "A" else v._frame))
        renderer = v.ctx.info["GL_RENDERER"]
    finally:
        v.close()
    med = {k: statistics.median(x) for k, x in ms.items()}
    return {
        "frames_to_converge": drawn,
        "gl_renderer": renderer,
        "median_ms": med,
        "ms": ms,
        "ratio_b_over_a": med["B"] / med["A"],
    }


def section(rec: dict | None) -> list[str]:
    """The performance document's section for the record (its command when there is none)."""
    L = ["## The viewer's still view (issue 21, lever b)", ""]
    if rec is None:
        return [*L, "Not measured yet: `python benchmarks/viewer_still.py`.", ""]
    m, w, h = rec["median_ms"], *rec["size"]
    L += [
        f"`{rec['command']}`, {rec['date']} at `{rec['git'].get('head', '?')[:7]}`, "
        f"{shown(rec['model'])} at {w}x{h}, {rec['rounds']} rounds x {rec['frames']} frames, "
        f"load {rec['machine'].get('loadavg_start')} at the start and "
        f"{rec['machine'].get('loadavg_end')} at the end, `{rec['gl_renderer']}` (GLX, Xvfb).",
        "",
        "A window frame of a still view (camera, settings, size and scene unchanged, the history "
        f"full after {rec['frames_to_converge']} frames) forced to redraw the maps took "
        f"{m['A']:.1f} ms (median); as the viewer now runs it, showing the last frame's maps "
        f"again, {m['B']:.1f} ms (**{rec['ratio_b_over_a']:.3f}x**). Any change redraws at the "
        "first cost; this is not the frame's cost, which the floors above measure.",
        "",
    ]
    return L


def main(argv=None) -> int:
    from obscurances.parsing import parse_size

    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--model", type=Path, default=DEFAULT_MODEL)
    p.add_argument("--size", type=parse_size, default=(800, 600))
    p.add_argument("--rounds", type=int, default=4)
    p.add_argument("--frames", type=int, default=2)
    p.add_argument("--json", type=Path, default=JSON)
    args = p.parse_args(argv)
    if not args.model.exists():
        raise SystemExit(f"viewer_still: {shown(args.model)} is missing (../shared/models)")
    rec = provenance(model=shown(args.model), size=list(args.size), rounds=args.rounds)
    rec["frames"] = args.frames
    with a_display():
        rec |= measure(args)
    write_json(args.json, finished(rec))
    print(f"viewer_still: B/A {rec['ratio_b_over_a']:.3f} ({rec['median_ms']})", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
