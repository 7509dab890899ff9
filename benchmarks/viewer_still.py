"""The viewer's still view: a window frame that redraws the maps against one that shows them
again (issue 21, lever b; ``Viewer._still_key``), interleaved in one viewer run.

    python benchmarks/viewer_still.py [--model PATH] [--size 800x600] [--rounds 4]
        [--frames 10] [--json docs/bench/viewer_still.json]

``obscurances view`` run as a user would (a subprocess: the benchmarks do not import the shell)
in one real window (GLFW under ``$DISPLAY``; without one, a private Xvfb), Crytek Sponza at the
README's interior camera, the viewer's own settings (a live view accumulates), the panel hidden,
scripted by ``--replay``. The view first draws until its history is full (``temporal_frames``
frames: from then on the viewer stops redrawing a still view). Per round, A: ``--frames`` window
frames each redrawn (each orbits the camera by one pixel and back, which redraws and keeps the
history: what every frame cost before the change), B: ``--frames`` window frames of the still
view as the viewer runs them; A first in even rounds, B in odd ones. The clock: a replay
screenshot ends every segment, and a segment's wall time is the difference of two screenshots'
modification times (so each segment, A's and B's alike, also holds one window read-back and PNG
write: B/A is an upper bound, closer to the truth the larger ``--frames``; the clock's grain is
the file system's timestamp, 4 ms on this machine's, spread over ``--frames``). What B measures is a
still view only: any change of camera, settings, size or scene redraws, at A's cost. Standard
library at import (performance_doc.py imports :func:`section`).
"""

from __future__ import annotations

import argparse
import contextlib
import json
import os
import select
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from toolkit import BENCH, SPONZA, finished, provenance, shown, write_json

DEFAULT_MODEL = SPONZA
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


def _replay(
    converge: int, rounds: int, frames: int
) -> tuple[list[dict], list[tuple[str, int]], int]:
    """The replay file's events, the (A or B, marker frame) of each segment, the frame count.

    A marker frame writes a screenshot (the clock: its file's modification time); a segment is
    the ``frames`` window frames after one marker up to the next. A's frames each orbit the
    camera by one pixel, alternately right and left (a camera change redraws; it keeps the
    history, renderer.py's history key has no camera, so the view stays converged), B's take no
    event (a still view)."""
    events, segments, at = [{"frame": converge, "screenshot": "0.png"}], [], converge
    for i in range(rounds):
        for name in "AB" if i % 2 == 0 else "BA":
            for k in range(1, frames + 1):
                if name == "A":
                    x = 400 + (k % 2)  # the cursor's x in window pixels: +1, then back
                    drag = {"button": "left", "from": [401 - k % 2, 300], "to": [x, 300]}
                    events.append({"frame": at + k, "drag": drag | {"steps": 1}})
            at += frames
            segments.append((name, at))
            events.append({"frame": at, "screenshot": f"{at}.png"})
    return events, segments, at


def measure(args) -> dict:
    """Runs ``obscurances view`` as a user would (``--frames``, ``--replay``, the panel hidden)
    and reads each segment's wall clock from its marker screenshots' modification times."""
    from toolkit import CAMERAS

    from obscurances.gl import create_context
    from obscurances.settings import SSOSettings

    converge = SSOSettings(temporal=True).temporal_frames  # the viewer's own defaults
    events, segments, total = _replay(converge + 2, args.rounds, args.frames)
    with tempfile.TemporaryDirectory(prefix="viewer-still-") as tmp:
        replay = Path(tmp) / "replay.json"
        replay.write_text(json.dumps(events), encoding="utf-8")
        w, h = args.size
        command = [sys.executable, "-m", "obscurances", "view", str(args.model), "--size",
                   f"{w}x{h}", *CAMERAS["sponza"].flags(), "--hide-ui", "--frames", str(total),
                   "--replay", str(replay)]  # fmt: skip
        done = subprocess.run(command, cwd=tmp, capture_output=True, text=True, check=False)
        if done.returncode != 0:
            raise SystemExit(f"viewer_still: obscurances view failed: {done.stderr.strip()}")
        mtime = {0: os.stat(Path(tmp) / "0.png").st_mtime_ns}
        mtime |= {at: os.stat(Path(tmp) / f"{at}.png").st_mtime_ns for _, at in segments}
    ms: dict[str, list[float]] = {"A": [], "B": []}
    previous = 0
    for name, at in segments:
        ms[name].append((mtime[at] - mtime[previous]) / 1e6 / args.frames)
        previous = at
    ctx = create_context()  # the same Mesa driver the window's GLX context gets
    renderer = ctx.info["GL_RENDERER"]
    ctx.release()
    med = {k: statistics.median(x) for k, x in ms.items()}
    return {
        "frames_to_converge": converge,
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
    p.add_argument("--frames", type=int, default=10, help="even: A's orbits go and come back")
    p.add_argument("--json", type=Path, default=JSON)
    args = p.parse_args(argv)
    if not args.model.exists():
        raise SystemExit(f"viewer_still: {shown(args.model)} is missing (../shared/models)")
    if args.frames < 2 or args.frames % 2:
        raise SystemExit(f"viewer_still: --frames {args.frames} is not an even number >= 2")
    rec = provenance(model=shown(args.model), size=list(args.size), rounds=args.rounds)
    rec["frames"] = args.frames
    with a_display():
        rec |= measure(args)
    write_json(args.json, finished(rec))
    print(f"viewer_still: B/A {rec['ratio_b_over_a']:.3f} ({rec['median_ms']})", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
