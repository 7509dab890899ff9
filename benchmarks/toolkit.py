"""The benchmarks' report machinery, in one module every script shares: provenance and the JSON
writer, the camera table, Markdown tables, sections between markers in a document, figures,
and interleaved timing through :mod:`obscurances.timing`.

Standard library only at import: bench_peers.py and cost_model.py start worker processes in
environments without the package's dependencies, and every script imports this first. What
needs the package (a :class:`~obscurances.Camera`, the timing of a renderer) or matplotlib
imports it inside the function. The scripts run as ``python benchmarks/NAME.py``, so this folder
is on ``sys.path``; ``common.py`` keeps what only the quality benchmarks share (scenes,
settings, argument types).
"""

from __future__ import annotations

import datetime
import json
import math
import os
import platform
import statistics
import subprocess
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any, NamedTuple

ROOT = Path(__file__).resolve().parents[1]
BENCH = ROOT / "docs" / "bench"  # the JSON records
IMG = ROOT / "docs" / "img"  # the figures
#: The shared models: ``../shared/models`` beside the repository, or $OBSCURANCES_MODELS.
MODELS = Path(os.environ.get("OBSCURANCES_MODELS") or ROOT.parent / "shared" / "models")


# ---------------------------------------------------------------------------------- cameras
class View(NamedTuple):
    """A fixed camera of a benchmark: eye and target in the scene's units, vertical fov in
    degrees (up is +y)."""

    eye: tuple[float, float, float]
    target: tuple[float, float, float]
    fov: float = 60.0

    def flags(self) -> list[str]:
        """The command line's words for it: ``--eye X,Y,Z --target X,Y,Z --fov F``."""
        vec = [",".join(f"{v:g}" for v in p) for p in (self.eye, self.target)]
        return ["--eye", vec[0], "--target", vec[1], "--fov", f"{self.fov:g}"]

    def text(self) -> str:
        """:meth:`flags` as one string, for a document."""
        return " ".join(self.flags())

    def camera(self, bounds=None):
        """The :class:`obscurances.Camera`, clipped to ``bounds`` (a scene's) when given."""
        from obscurances import Camera

        cam = Camera(self.eye, self.target, fov=self.fov)
        return cam if bounds is None else cam.with_clip_planes(bounds)


#: The one camera table. The closed interiors get a camera inside (auto-framing would see the
#: roof); Sponza's is the README's interior view, which every Sponza benchmark uses.
CAMERAS: dict[str, View] = {
    "sponza": View((1150, 180, -60), (-800, 420, 60)),
    "sibenik": View((-18, -10, 0), (10, -9, 0)),
    "breakfast-room": View((0, 2, 9), (0, 1.5, 0)),
}
SPONZA = MODELS / "crytek-sponza" / "sponza.glb"


# ---------------------------------------------------------------------------------- provenance
def shown(path: str | os.PathLike) -> str:
    """A path as a document writes it: relative to the repository (``../shared/models/...``),
    so that no document holds the absolute paths of the machine it ran on; a built-in scene
    name (no such file) as it is."""
    p = Path(path)
    if not p.exists():
        return str(path)
    return os.path.relpath(p.resolve(), ROOT)


def shown_command(words: Sequence | None = None) -> str:
    """A command line (default: this process's, as ``python benchmarks/NAME.py ...``) with its
    existing paths :func:`shown`."""
    if words is None:
        words = ["python", shown(sys.argv[0]), *sys.argv[1:]]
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


def today() -> str:
    """The date and time a record is stamped with (UTC, to the second)."""
    return datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds")


def provenance(**extra) -> dict:
    """A record's head: the command that wrote it, when, the machine (with its load) and the
    git state, then ``extra``. Close it with :func:`finished` when the measurement is done."""
    return {
        "command": shown_command(),
        "date": today(),
        "machine": machine(),
        "git": git_state(),
        **extra,
    }


def finished(record: dict) -> dict:
    """``record`` with the load at the end under its machine (a load that rose while it ran
    says the ratios shared the machine with something)."""
    record.setdefault("machine", {})["loadavg_end"] = loadavg()
    return record


def plain(x: Any, digits: int | None = None):
    """``x`` as strict JSON values: NumPy scalars and arrays as numbers and lists, paths
    :func:`shown`, an infinite float as "inf" or "-inf" and NaN as null (as
    :func:`obscurances.compare.to_json`), floats rounded to ``digits`` significant digits where
    given."""
    if isinstance(x, dict):
        return {k: plain(v, digits) for k, v in x.items()}
    if isinstance(x, list | tuple):
        return [plain(v, digits) for v in x]
    if hasattr(x, "tolist"):
        return plain(x.tolist(), digits)
    if isinstance(x, os.PathLike):
        return shown(x)
    if isinstance(x, float) and not math.isfinite(x):
        return "inf" if x > 0 else ("-inf" if x < 0 else None)
    if isinstance(x, float) and digits:
        return float(f"{x:.{digits}g}")
    return x


def write_json(path: Path, record, indent: int | None = 1, sort_keys: bool = False, digits=None):
    """Write ``record`` (:func:`plain`, floats to ``digits`` significant digits where given) as
    JSON with a final newline, ``indent=None`` compact, whole or not at all (a temporary file
    beside it, renamed over it); makes the folder. Returns ``path``."""
    seps = (",", ":") if indent is None else None
    text = json.dumps(plain(record, digits), indent=indent, sort_keys=sort_keys, separators=seps)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(text + "\n")
    tmp.replace(path)
    return path


def read_json(path: Path):
    """A record written by :func:`write_json`, or a clear exit naming the file and the fix."""
    try:
        return json.loads(path.read_text())
    except (OSError, ValueError) as e:
        raise SystemExit(f"cannot read {shown(path)} ({e}): run the measurement first") from None


# ---------------------------------------------------------------------------------- progress
_LOG: list[Path] = []


def log_to(path: Path | None) -> None:
    """Also append :func:`log`'s lines to ``path`` (None: the terminal only)."""
    _LOG[:] = [] if path is None else [path]


def log(text: str) -> None:
    """A progress line with the time of day, on stdout (and the :func:`log_to` file)."""
    stamp = datetime.datetime.now().strftime("%H:%M:%S")
    print(f"{stamp} {text}", flush=True)
    for path in _LOG:
        with path.open("a") as f:
            f.write(f"{stamp} {text}\n")


# ---------------------------------------------------------------------------------- tables
def fmt(x, digits: int = 4) -> str:
    """A number with ``digits`` decimals, "–" for a missing one."""
    return "–" if x is None else f"{x:.{digits}f}"


def pct(x) -> str:
    """A ratio less one as a signed percentage, "–" for a missing one."""
    return "–" if x is None else f"{x * 100:+.1f} %"


def mae_ssim(m: dict | None) -> str:
    """A table's "MAE / SSIM" cell of a metrics dict (4 and 3 decimals, "–" for missing)."""
    return f"{fmt(None if m is None else m['mae'])} / {fmt(None if m is None else m['ssim'], 3)}"


def geomean(xs) -> float | None:
    """The geometric mean of the positive numbers of ``xs`` (None where there are none)."""
    xs = [x for x in xs if x is not None and x > 0]
    return math.exp(sum(math.log(x) for x in xs) / len(xs)) if xs else None


def md_table(
    header: str | Sequence, rows: Sequence[Sequence], align: str | None = None
) -> list[str]:
    """A Markdown table's lines. ``header``: the column titles, or one string of them joined by
    " | "; cells are ``str()``-ed. ``align`` one letter per column, "l" or "r" (default: the
    first left, the others right)."""
    header = header.split(" | ") if isinstance(header, str) else header
    align = align or "l" + "r" * (len(header) - 1)
    sep = ["---:" if a == "r" else "---" for a in align]
    return [
        "| " + " | ".join(str(c) for c in header) + " |",
        "| " + " | ".join(sep) + " |",
        *("| " + " | ".join(str(c) for c in r) + " |" for r in rows),
    ]


# ---------------------------------------------------------------------------------- sections
def markers(name: str) -> tuple[str, str]:
    """The two HTML comments that hold a generated section ``name`` in a document."""
    return f"<!-- {name}:start -->", f"<!-- {name}:end -->"


def _span(text: str, name: str) -> tuple[int, int] | None:
    """Where section ``name`` lies in ``text``: from its start marker to past its end marker
    (the spelling ``:begin`` is read too: docs/quality.md's estimators section has it)."""
    for start in (markers(name)[0], f"<!-- {name}:begin -->"):
        end = markers(name)[1]
        if start in text and end in text[text.index(start) :]:
            i = text.index(start)
            return i, text.index(end, i) + len(end)
    return None


def read_section(doc: Path, name: str) -> str | None:
    """Section ``name`` of ``doc``, its markers included (None where it has none)."""
    text = doc.read_text() if doc.exists() else ""
    span = _span(text, name)
    return None if span is None else text[span[0] : span[1]]


def write_section(doc: Path, name: str, body: str | Sequence[str], before: str | None = None):
    """Put ``body`` (text, or lines) between section ``name``'s markers in ``doc``, the rest of
    the document as it was. A document without them gets the section before the first
    ``before`` (a heading, say) or, without one, at its end; a missing document is made."""
    body = body if isinstance(body, str) else "\n".join(body)
    start, end = markers(name)
    text = doc.read_text() if doc.exists() else ""
    span = _span(text, name)
    if span is not None:
        start = text[span[0] : text.index("-->", span[0]) + 3]  # keep the document's spelling
        block = f"{start}\n{body.strip(chr(10))}\n{end}"
        text = text[: span[0]] + block + text[span[1] :]
    elif before is not None and before in text:
        i = text.index(before)
        text = text[:i] + f"{start}\n{body.strip(chr(10))}\n{end}\n\n" + text[i:]
    else:
        text = text.rstrip("\n") + ("\n\n" if text else "") + f"{start}\n{body.strip()}\n{end}\n"
    doc.write_text(text)
    print(f"wrote section '{name}' of {shown(doc)}", file=sys.stderr)


# ---------------------------------------------------------------------------------- figures
def figure(width: float, height: float, dpi: int = 90):
    """A matplotlib Figure (inches, constrained layout) on the Agg canvas: no display, no
    pyplot state shared between figures."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(width, height), dpi=dpi, layout="constrained")
    FigureCanvasAgg(fig)
    return fig


def save_figure(fig, path: Path, palette: bool = True) -> Path:
    """Save ``fig`` as a PNG at ``path`` (making the folder); ``palette``: rewritten as a
    256-colour palette PNG, a third of the bytes (plots only, not rendered images)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path)
    return palette_png(path) if palette else path


def palette_png(path: Path) -> Path:
    """Rewrite the PNG at ``path`` as a 256-colour palette PNG (plots and their panels only)."""
    from PIL import Image

    with Image.open(path) as img:
        small = img.convert("RGB").quantize(256, method=Image.Quantize.MEDIANCUT)
    small.save(path, optimize=True)
    return path


# ---------------------------------------------------------------------------------- timing
def interleaved(
    renderer, camera, configs: Sequence, size, rounds: int, frames: int, groups: dict | None = None
) -> list[dict]:
    """Per-pass timing of several settings on one scene, interleaved round by round
    (:func:`obscurances.timing.interleaved_laps`: a slow spell of a shared machine falls on all
    of them). Returns per configuration its medians over all rounds: ``frame_ms`` (the passes'
    sum), ``pass_ms``, and the fastest frame's ``frame_ms_min``/``pass_ms_min`` (other load
    only adds time), with ``frame_ms_all``, every frame's sum in order; and per ``groups``
    entry (a key and the passes it sums) that sum's median and ``_min``."""
    from obscurances.timing import interleaved_laps

    out = []
    for laps in interleaved_laps(renderer, camera, list(configs), size, rounds, frames):
        sums = {"frame_ms": [sum(t.values()) for t in laps]}
        for key, names in (groups or {}).items():
            sums[key] = [sum(t.get(k, 0.0) for k in names) for t in laps]
        passes: dict[str, list[float]] = {}
        for t in laps:
            for k, v in t.items():
                passes.setdefault(k, []).append(v)
        rec = {k: statistics.median(v) for k, v in sums.items()}
        rec |= {f"{k}_min": min(v) for k, v in sums.items()}
        rec["frame_ms_all"] = sums["frame_ms"]
        rec["pass_ms"] = {k: statistics.median(v) for k, v in passes.items()}
        rec["pass_ms_min"] = {k: min(v) for k, v in passes.items()}
        out.append(rec)
    return out


def interleaved_frames(renderer, camera, configs: dict, size, rounds: int, frames: int = 2):
    """Median milliseconds of a whole frame as an application draws it (every pass submitted,
    one finish: :func:`obscurances.timing.wall_ms`) per named configuration of ``configs``,
    interleaved: per round each draws one untimed frame after the switch, then ``frames``
    timed ones."""
    from obscurances.timing import wall_ms

    times: dict[str, list[float]] = {k: [] for k in configs}

    def frame(s) -> None:
        renderer.render(camera, s, size, keep_bands=False)
        renderer.ctx.finish()

    for _ in range(rounds):
        for k, s in configs.items():
            frame(s)
            times[k] += [wall_ms(lambda s=s: frame(s)) for _ in range(frames)]
    return {k: statistics.median(v) for k, v in times.items()}
