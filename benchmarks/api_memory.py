"""Memory of the Python API over many calls (issue 14, item 1), and of one frame per pixel.

    python benchmarks/api_memory.py [--calls 1000] [--size 64x48] [--out docs/bench/api_memory.json]

Three measurements, each in a fresh process, printed (and written) as one JSON object:

* ``calls``: ``render_scene`` then ``compute_obscurances`` without ``renderer=``, ``--calls``
  times each in one process; resident memory (VmRSS) after 10 calls and at the end. Each call
  makes a headless GL context and releases it before returning.
* ``leak_baseline``: what each call cost when the context was kept (a ``Renderer()`` per call,
  never released, as the API did before): RSS growth per call over 30 calls, same size.
* ``frame_bytes_per_pixel``: peak resident and virtual growth of one ``render_scene`` plus
  ``write_outputs``, from 512x512 to 2048x2048, per added pixel: the figure behind
  ``obscurances.api.SOFTWARE_BYTES_PER_PIXEL`` (the estimate must not be below it).
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import textwrap
from pathlib import Path

from common import size
from toolkit import write_json

# Every child's head: a /proc/self/status field in KiB.
PRELUDE = """
import json, sys

def kib(key):
    for line in open("/proc/self/status"):
        if line.startswith(key):
            return int(line.split()[1])
"""

CALLS = """
from obscurances import compute_obscurances, render_scene

calls, w, h = int(sys.argv[1]), int(sys.argv[2]), int(sys.argv[3])
marks = {}
for i in range(1, calls + 1):
    m = render_scene("plane", size=(w, h))
    compute_obscurances(m.position, m.normal, m.albedo, m.projection, mask=m.mask)
    if i in (10, calls // 2, calls):
        marks[i] = round(kib("VmRSS:") / 1024, 1)
print(json.dumps(marks))
"""

LEAK = """
from obscurances import render_scene
from obscurances.renderer import Renderer

def rss():
    return kib("VmRSS:") / 1024

calls, w, h = int(sys.argv[1]), int(sys.argv[2]), int(sys.argv[3])
kept = []
for i in range(calls):
    kept.append(Renderer())  # the context the API used to keep
    render_scene("plane", size=(w, h), renderer=kept[-1])
    if i == 4:
        start = rss()
print(json.dumps((rss() - start) / (calls - 5)))
"""

FRAME = """
import tempfile
from obscurances import render_scene
from obscurances.output import write_outputs

def status(key):
    return kib(key) * 1024

side = int(sys.argv[1])
rss0, vm0 = status("VmHWM:"), status("VmPeak:")
maps = render_scene("default", size=(side, side))
with tempfile.TemporaryDirectory() as out:
    write_outputs(maps, out)
print(json.dumps([status("VmHWM:") - rss0, status("VmPeak:") - vm0]))
"""


def _run(code: str, *args: object) -> object:
    out = subprocess.run(
        [sys.executable, "-c", textwrap.dedent(PRELUDE + code), *map(str, args)],
        capture_output=True,
        text=True,
        check=True,
    )
    return json.loads(out.stdout.strip().splitlines()[-1])


def main() -> None:
    from obscurances.api import SOFTWARE_BYTES_PER_PIXEL

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--calls", type=int, default=1000)
    parser.add_argument("--size", type=size, default=(64, 48), help="WxH; default 64x48")
    parser.add_argument("--out", type=Path, default=None, help="also write the JSON here")
    args = parser.parse_args()
    w, h = args.size

    marks = _run(CALLS, args.calls, w, h)
    first, last = marks[str(10)], marks[str(args.calls)]
    small, large = _run(FRAME, 512), _run(FRAME, 2048)
    added = 2048**2 - 512**2
    result = {
        "size": [w, h],
        "calls": {
            "count": args.calls,
            "rss_mb": marks,
            "growth_mb_from_call_10": round(last - first, 1),
            "growth_kb_per_call": round((last - first) * 1024 / (args.calls - 10), 2),
        },
        "leak_baseline": {"calls": 30, "rss_mb_per_call": round(_run(LEAK, 30, w, h), 2)},
        "frame_bytes_per_pixel": {
            "resident": round((large[0] - small[0]) / added, 1),
            "virtual": round((large[1] - small[1]) / added, 1),
            "estimate_used": SOFTWARE_BYTES_PER_PIXEL,
        },
    }
    print(json.dumps(result, indent=2))
    if args.out:
        write_json(args.out, result, indent=2)


if __name__ == "__main__":
    main()
