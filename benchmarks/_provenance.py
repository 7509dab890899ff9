"""Where a benchmark's numbers came from: the machine's load and the code's git state.

Shared by the benchmark scripts (they run as ``python benchmarks/NAME.py``, so this folder is
on ``sys.path``); standard library only, since bench_peers.py also runs in the peers' venv.
"""

from __future__ import annotations

import os
import platform
import subprocess
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
#: The shared models: ``../shared/models`` beside the repository, or $OBSCURANCES_MODELS.
MODELS = Path(os.environ.get("OBSCURANCES_MODELS") or ROOT.parent / "shared" / "models")


def shown(path: str | os.PathLike) -> str:
    """A path as a document writes it: relative to the repository (``../shared/models/...``),
    so that no document holds the absolute paths of the machine it ran on; a built-in scene
    name (no such file) as it is."""
    p = Path(path)
    if not p.exists():
        return str(path)
    return os.path.relpath(p.resolve(), ROOT)


def shown_command(words) -> str:
    """A command line with its existing paths :func:`shown`."""
    return " ".join(shown(w) if os.sep in str(w) else str(w) for w in words)


def loadavg() -> list[float] | None:
    """The 1, 5 and 15 minute load averages (None where /proc is not there): on a shared
    2-core machine, the first thing to read beside any frame time."""
    try:
        return [float(x) for x in Path("/proc/loadavg").read_text().split()[:3]]
    except OSError:
        return None


def git_state() -> dict:
    """HEAD and the files changed against it under src/ (the code under test may be edited
    while a long benchmark runs); {} outside a git checkout."""
    try:
        run = {"cwd": ROOT, "capture_output": True, "text": True, "timeout": 30}
        head = subprocess.run(["git", "rev-parse", "HEAD"], **run).stdout.strip()
        dirty = subprocess.run(["git", "status", "--porcelain", "src"], **run).stdout
        return {"head": head, "changed_under_src": [d.strip() for d in dirty.splitlines()]}
    except (OSError, subprocess.SubprocessError):
        return {}


def machine() -> dict:
    """The machine a benchmark ran on, and its load when it started."""
    return {
        "platform": platform.platform(),
        "python": platform.python_version(),
        "cpus": os.cpu_count(),
        "loadavg_start": loadavg(),
    }
