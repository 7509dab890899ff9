"""obscurances dataset and Ray's processes (issue 23): Ray is not started where it cannot pay, an
address nobody answers is refused before --out is touched, and no Ray process outlives a run
interrupted (SIGINT) or killed (SIGKILL): real subprocesses, their processes read from /proc.
"""

from __future__ import annotations

import contextlib
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from obscurances.dataset import run_dataset
from obscurances.errors import ObscuranceError

from .test_dataset import RESUME, SMALL, quiet, write_manifest


def test_ray_is_not_started_where_it_cannot_pay(tmp_path):
    """Issue 23: for a small manifest Ray was slower than one process (14.5 s against 9.1 s);
    below RAY_MIN_RAYS the auto engine runs in this process and says so in one line."""
    ray = pytest.importorskip("ray", reason="Ray is not installed (the dataset extra)")
    if ray.is_initialized():
        pytest.skip("a Ray session is running in this process (it would be used as it is)")
    from obscurances.dataset.run import RAY_MIN_RAYS

    manifest = write_manifest(tmp_path, SMALL)  # 12 samples of 64x48, 8 rays, 2 references
    assert 12 * 64 * 48 * 8 * 2 < RAY_MIN_RAYS
    said: list[str] = []
    summary = run_dataset(manifest, tmp_path / "out", echo=said.append)
    assert (summary.engine, summary.written) == ("process", 12)
    assert len(said) == 1 and "fewer than starting Ray pays for" in said[0]
    assert not ray.is_initialized()


def test_an_address_no_one_answers_is_refused_before_out_is_touched(tmp_path):
    pytest.importorskip("ray", reason="Ray is not installed (the dataset extra)")
    manifest = write_manifest(tmp_path, SMALL)
    with pytest.raises(ObscuranceError, match=r"no Ray cluster answers at --address 127.0.0.1:1"):
        run_dataset(manifest, tmp_path / "out", address="127.0.0.1:1", echo=quiet)
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGKILL], ids=["SIGINT", "SIGKILL"])
def test_no_ray_process_outlives_a_run_interrupted_or_killed(tmp_path, sig):
    """Issue 23: after Ctrl-C or a kill of a dataset run, two Ray processes (~200 MB) lingered
    for a minute. A real run on its own local Ray (a subprocess) is sent the signal after its
    first sample; every process it started (read from /proc while it ran) must be gone within
    a bounded wait (ray.shutdown on Ctrl-C; the reaper after SIGKILL)."""
    pytest.importorskip("ray", reason="Ray is not installed (the dataset extra)")
    if not Path("/proc/self").is_dir():
        pytest.skip("needs /proc (Linux)")
    manifest = write_manifest(tmp_path, RESUME)
    out = tmp_path / "out"
    code = (
        "from obscurances.dataset import run_dataset; "
        f"run_dataset({str(manifest)!r}, {str(out)!r}, engine='ray', workers=1)"
    )
    proc = subprocess.Popen([sys.executable, "-c", code], stderr=subprocess.DEVNULL)
    seen: dict[int, tuple[str, bytes]] = {}
    try:
        deadline = time.monotonic() + 120
        while not (out / "index.jsonl").exists() or not (out / "index.jsonl").read_text():
            assert time.monotonic() < deadline and proc.poll() is None, "no sample in 120 s"
            seen.update(descendants(proc.pid))
            time.sleep(0.1)
        seen.update(descendants(proc.pid))
        os.kill(proc.pid, sig)
    finally:
        proc.wait(timeout=60)
    assert any(b"raylet" in cmd for _, cmd in seen.values()), "Ray was not started"
    deadline = time.monotonic() + 20
    while alive(seen) and time.monotonic() < deadline:
        time.sleep(0.2)
    assert not alive(seen), f"left running: {[seen[p][1][:60] for p in alive(seen)]}"


def descendants(root: int) -> dict[int, tuple[str, bytes]]:
    """The processes under ``root`` now: {pid: (start time, command line)}."""
    children: dict[int, list[int]] = {}
    for d in Path("/proc").iterdir():
        with contextlib.suppress(OSError, IndexError, ValueError):
            ppid = int((d / "stat").read_text().rsplit(")", 1)[1].split()[1])
            children.setdefault(ppid, []).append(int(d.name))
    found, todo = {}, [root]
    while todo:
        for pid in children.get(todo.pop(), []):
            with contextlib.suppress(OSError, IndexError):
                stat = (Path("/proc") / str(pid) / "stat").read_text().rsplit(")", 1)[1].split()
                found[pid] = (stat[19], (Path("/proc") / str(pid) / "cmdline").read_bytes())
            todo.append(pid)
    return found


def alive(seen: dict[int, tuple[str, bytes]]) -> list[int]:
    """Those of ``seen`` still running (the same start time: not a reused id; not a zombie)."""
    out = []
    for pid, (start, _) in seen.items():
        with contextlib.suppress(OSError, IndexError):
            stat = (Path("/proc") / str(pid) / "stat").read_text().rsplit(")", 1)[1].split()
            if stat[0] != "Z" and stat[19] == start:
                out.append(pid)
    return out
