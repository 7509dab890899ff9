"""The one output writer (obscurances.output.write_files) under hostile conditions (issue 14,
items 2 to 5): concurrent writers, SIGTERM while writing, a full disk, folders named like an
output. Processes are real (subprocesses), disks are real (a file-size limit stands in for a
full one: the writes fail with EFBIG exactly where ENOSPC would).
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from obscurances.errors import ObscuranceError
from obscurances.output import write_outputs
from obscurances.trace import Reference, write_reference

# Builds synthetic Maps (no GL: the writer is what is tested) of one grey level per writer.
MAPS = """
import numpy as np
from obscurances.renderer import Maps

def maps(level, h=48, w=64):
    one = np.full((h, w), level, np.float32)
    rgb = np.full((h, w, 3), level, np.float32)
    return Maps(position=rgb, normal=rgb, albedo=rgb, mask=np.ones((h, w), bool), low=one,
                mid=one, high=one, low_rgb=rgb, mid_rgb=rgb, high_rgb=rgb, obscurance=one,
                obscurance_rgb=rgb, final=rgb, view=np.eye(4), projection=np.eye(4),
                settings="{}")
"""
_ns: dict = {}
exec(MAPS, _ns)  # the same helper here and in the child processes
maps = _ns["maps"]


@pytest.fixture(scope="module")
def outputs(tmp_path_factory) -> set[str]:
    """The file names a frame's output has (the PNGs, maps.npz, ...), as the writer says."""
    return {p.name for p in write_outputs(maps(0.5), tmp_path_factory.mktemp("names"))}


def tree(root: Path) -> dict[str, bytes | None]:
    """Every path under ``root`` with its bytes (None for folders)."""
    return {
        str(p.relative_to(root)): (None if p.is_dir() else p.read_bytes())
        for p in sorted(root.rglob("*"))
    }


def _child(code: str, *args: str, **kwargs) -> subprocess.Popen:
    full = MAPS + textwrap.dedent(code)
    return subprocess.Popen(
        [sys.executable, "-c", full, *args],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        **kwargs,
    )


def test_folder_named_like_an_output_is_never_replaced(tmp_path):
    """--out X where X/final.png is a folder holding a user's file: refused with one line,
    nothing changed (before, the folder and the user's file were deleted)."""
    out = tmp_path / "X"
    (out / "final.png").mkdir(parents=True)
    (out / "final.png" / "u").write_text("the user's")
    before = tree(tmp_path)
    with pytest.raises(ObscuranceError, match="is a folder, where an output file goes"):
        write_outputs(maps(0.5), out)
    assert tree(tmp_path) == before


def test_reference_npz_folder_leaves_no_pngs(tmp_path):
    """reference whose reference.npz is a folder: refused, no PNGs left (before: seven)."""
    out = tmp_path / "ref"
    (out / "reference.npz").mkdir(parents=True)
    before = tree(tmp_path)
    ref = Reference(maps(0.5), 4, 0, False, 0, 1.0, 0.0, 1)
    with pytest.raises(ObscuranceError, match=r"reference\.npz' is a folder"):
        write_reference(ref, out)
    assert tree(tmp_path) == before


FULL_DISK = """
import resource, sys
from obscurances.errors import ObscuranceError
what, out = sys.argv[1], sys.argv[2]
m = maps(0.25, 120, 160)
rng = np.random.default_rng(0)
m.low[:], m.final[:] = rng.random(m.low.shape), rng.random(m.final.shape)  # noise: large files
resource.setrlimit(resource.RLIMIT_FSIZE, (20_000, resource.RLIM_INFINITY))
try:
    if what == "render":
        from obscurances.output import write_outputs
        write_outputs(m, out)
    elif what == "reference":
        from obscurances.trace import Reference, write_reference
        write_reference(Reference(m, 4, 0, False, 0, 1.0, 0.0, 1), out)
    else:
        from obscurances.compare import write_figures
        a = m.arrays()
        b = {k: np.asarray(v) * 0.5 if v.dtype.kind == "f" else v for k, v in a.items()}
        write_figures(a, b, out)
except ObscuranceError as exc:
    print("refused:", exc)
"""


@pytest.mark.parametrize("what", ["render", "reference", "compare"])
def test_full_disk_leaves_out_as_it_was(tmp_path, what):
    """render, reference and compare --out on a full disk (a child under RLIMIT_FSIZE): one
    line, and --out byte for byte as it was (before, compare left a truncated PNG)."""
    out = tmp_path / "out"
    out.mkdir()
    (out / "keep.txt").write_text("mine")
    (out / "final.png").write_bytes(b"an earlier run's")
    (out / "low_compare.png").write_bytes(b"an earlier comparison")
    before = tree(tmp_path)
    proc = _child(FULL_DISK, what, str(out))
    stdout, stderr = proc.communicate(timeout=120)
    assert proc.returncode == 0, stderr[-2000:]
    assert "refused: cannot write the outputs" in stdout and "File too large" in stdout
    assert tree(tmp_path) == before


WRITER = """
import json, os, sys, time
from obscurances.errors import ObscuranceError
from obscurances.output import write_outputs
level, out, rounds, start = float(sys.argv[1]), sys.argv[2], int(sys.argv[3]), float(sys.argv[4])
names = set(sys.argv[5].split(","))
m = maps(level, 12, 16)
counts = {"ok": 0, "errors": 0, "missing": 0}
while time.time() < start:  # both writers begin together
    time.sleep(0.001)
for _ in range(rounds):
    try:
        write_outputs(m, out)
    except ObscuranceError:
        counts["errors"] += 1
        continue
    counts["ok"] += 1
    counts["missing"] += bool(names - set(os.listdir(out)))  # checked right after a success
print(json.dumps(counts))
"""


def test_concurrent_writers_lose_no_file(tmp_path, outputs):
    """Two processes write one --out 30 times each, in step. Every write succeeds and leaves
    every file in place (before the lock, one writer's rollback deleted the other's files,
    and files went missing between two os.replace calls)."""
    out = tmp_path / "out"
    start = str(time.time() + 1.5)
    names = ",".join(sorted(outputs))
    procs = [_child(WRITER, level, str(out), "30", start, names) for level in ("0.2", "0.8")]
    results = [p.communicate(timeout=180) for p in procs]
    for p, (stdout, stderr) in zip(procs, results, strict=True):
        assert p.returncode == 0, stderr[-2000:]
        assert json.loads(stdout) == {"ok": 30, "errors": 0, "missing": 0}
    assert {p.name for p in out.iterdir()} == outputs  # nothing missing, no staging left
    with np.load(out / "maps.npz") as z:
        level = float(z["low"][0, 0])
    low = np.asarray(Image.open(out / "low.png"))
    assert low[0, 0, 0] == round(level * 255)  # the PNGs and maps.npz come from the same writer


TERMINATED = """
import sys
from obscurances.output import write_outputs
m = maps(0.5, 512, 512)
print("ready", flush=True)
try:
    while True:
        write_outputs(m, sys.argv[1])
except KeyboardInterrupt:
    print("interrupted", flush=True)
    sys.exit(130)
"""


@pytest.mark.parametrize("delay", [0.3, 0.8])
def test_sigterm_while_writing_leaves_no_staging(tmp_path, delay, outputs):
    """SIGTERM to a process in the middle of writing outputs: rolled back like Ctrl-C, no
    .obscurances-* folder left (before, one stayed beside --out)."""
    out = tmp_path / "out"
    proc = _child(TERMINATED, str(out))
    assert proc.stdout.readline().strip() == "ready"
    time.sleep(delay)
    proc.send_signal(signal.SIGTERM)
    _, stderr = proc.communicate(timeout=60)
    # Killed outside the writer (SIGTERM's default) or rolled back inside it: either way no
    # staging folder, and --out holds a complete set (or nothing yet).
    assert proc.returncode in (130, -signal.SIGTERM), stderr[-2000:]
    leftovers = [p for p in tmp_path.rglob(".obscurances-*")]
    assert leftovers == []
    names = {p.name for p in out.iterdir()} if out.exists() else set()
    assert names in (set(), outputs)


def test_write_files_reports_its_paths(tmp_path, outputs):
    paths = write_outputs(maps(0.5), tmp_path / "a" / "b")
    assert {p.name for p in paths} == outputs and all(p.is_file() for p in paths)
    assert json.loads(np.load(tmp_path / "a" / "b" / "maps.npz")["settings"].item()) == {}
    assert os.listdir(tmp_path / "a" / "b") and not list(tmp_path.rglob(".obscurances-*"))


def _obj_grid(path: Path, n: int = 60) -> None:
    """An OBJ height field of 2 n^2 triangles with a material (trimesh's MTL parser runs)."""
    i, j = np.meshgrid(np.arange(n + 1), np.arange(n + 1), indexing="ij")
    v = np.stack([i.ravel(), np.sin(i.ravel() * 0.3) * np.cos(j.ravel() * 0.2), j.ravel()], 1)
    k = (i[:-1, :-1] * (n + 1) + j[:-1, :-1]).ravel() + 1
    faces = np.concatenate(
        [np.stack([k, k + 1, k + n + 2], 1), np.stack([k, k + n + 2, k + n + 1], 1)]
    )
    lines = ["mtllib m.mtl", "usemtl grey", *(f"v {a:g} {b:g} {c:g}" for a, b, c in v)]
    lines += [f"f {a} {b} {c}" for a, b, c in faces]
    path.write_text("\n".join(lines) + "\n")
    (path.parent / "m.mtl").write_text("newmtl grey\nKd 0.7 0.7 0.7\n")


def _wait_for_numpy(proc: subprocess.Popen) -> None:
    """Until the child has NumPy mapped: it is then past the interpreter's own start-up (whose
    interrupt Python reports itself) and inside obscurances' main."""
    maps_file = Path(f"/proc/{proc.pid}/maps")
    for _ in range(3000):
        if proc.poll() is not None or "_multiarray_umath" in maps_file.read_text():
            return
        time.sleep(0.002)


def _signal_mid_run(tmp_path, command: str, delay: float, sig: int, status: int, line: str):
    """``command`` on a model that takes a few seconds, ``sig`` sent ``delay`` seconds after
    NumPy loaded: exit ``status``, the one stderr line ``line``, and --out as it was."""
    model = tmp_path / "grid.obj"
    _obj_grid(model)
    out = tmp_path / "out"
    out.mkdir()
    (out / "keep.txt").write_text("mine")
    before = tree(out)
    flags = ["--frames", "8"] if command == "render" else ["--spp", "256"]
    proc = subprocess.Popen(
        [sys.executable, "-m", "obscurances", command, str(model), "--size", "320x240",
         *flags, "--out", str(out)],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
    )  # fmt: skip
    _wait_for_numpy(proc)
    time.sleep(delay)
    assert proc.poll() is None, "the run ended before the signal: make it longer"
    proc.send_signal(sig)
    _, stderr = proc.communicate(timeout=120)
    assert proc.returncode == status, stderr[-2000:]
    assert stderr.strip().splitlines() == [line]
    assert tree(out) == before


@pytest.mark.skipif(not Path("/proc/self/maps").exists(), reason="needs Linux's /proc")
@pytest.mark.parametrize(
    ("command", "delay"),
    [("render", 0.0), ("render", 0.2), ("render", 0.5), ("render", 0.9), ("render", 1.4),
     ("reference", 0.3), ("reference", 1.2)],
)  # fmt: skip
def test_ctrl_c_at_any_moment_is_one_line_and_out_as_it_was(tmp_path, command, delay):
    """A Ctrl-C while the package imports, while trimesh reads the model (its optional-import
    wrappers and parsers catch BaseException), while rendering or while writing: exit 130,
    one line, --out as it was. Before, trimesh swallowed it and the run overwrote --out, and
    an interrupt during the imports printed a traceback."""
    _signal_mid_run(tmp_path, command, delay, signal.SIGINT, 130, "obscurances: interrupted")


@pytest.mark.skipif(sys.platform == "darwin", reason="macOS file systems refuse non-UTF-8 names")
def test_out_named_with_bytes_that_are_not_utf8(tmp_path):
    """render --out with a name that is not UTF-8: written, or refused in one line (an encoder
    that cannot take the path) with --out as it was; never a traceback, and printable."""
    out = os.path.join(os.fsencode(tmp_path), b"caf\xe9")
    proc = subprocess.run(
        [sys.executable, "-m", "obscurances", "render", "plane", "--size", "16x12", "--out", out],
        capture_output=True,
    )
    lines = (proc.stdout + proc.stderr).decode("utf-8").strip().splitlines()
    assert proc.returncode in (0, 2) and len(lines) == 1, lines
    assert "caf\\xe9" in lines[0]
    if proc.returncode == 2:
        assert os.listdir(tmp_path) == []


@pytest.mark.skipif(not Path("/proc/self/maps").exists(), reason="needs Linux's /proc")
@pytest.mark.parametrize(
    ("command", "delay"),
    [("render", 0.0), ("render", 0.5), ("render", 1.4), ("reference", 0.3)],
)  # fmt: skip
def test_sigterm_at_any_moment_exits_143(tmp_path, command, delay):
    """SIGTERM while the package imports, while reading the model, rendering or writing: exit
    143 (128 + 15) with the one line 'obscurances: terminated' and --out as it was, whatever
    the phase (issue 23: before, -15 in most phases and 130 'interrupted' while writing)."""
    _signal_mid_run(tmp_path, command, delay, signal.SIGTERM, 143, "obscurances: terminated")


def test_staging_folders_of_dead_runs_are_removed_by_the_next_run(tmp_path):
    """A staging folder left by a run that died (SIGKILL) is removed by the next run into
    that folder; a live process's is left alone (issue 23: before, they stayed for ever)."""
    out = tmp_path / "out"
    write_outputs(maps(0.5), out)
    dead = subprocess.Popen([sys.executable, "-c", "pass"])
    dead.wait()  # its PID names no process now
    (out / f".obscurances-{dead.pid}-x1").mkdir()
    (out / f".obscurances-{dead.pid}-x1" / "final.png").write_bytes(b"half a file")
    (out / f".obscurances-{os.getppid()}-x2").mkdir()  # a live process's: not ours to remove
    write_outputs(maps(0.25), out)
    assert sorted(p.name for p in out.glob(".obscurances-*")) == [f".obscurances-{os.getppid()}-x2"]


def test_animate_removes_a_dead_run_s_staging_beside_its_video(tmp_path):
    """The same for animate's staging beside an .mp4 or .gif."""
    from obscurances.cli import main

    dead = subprocess.Popen([sys.executable, "-c", "pass"])
    dead.wait()
    (tmp_path / f".obscurances-{dead.pid}-y").mkdir()
    assert main(["animate", "slide", "--out", str(tmp_path / "a.gif"), "--size", "16x12",
                 "--frames", "2"]) == 0  # fmt: skip
    assert [p.name for p in tmp_path.iterdir()] == ["a.gif"]
