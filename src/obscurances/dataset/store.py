"""The dataset folder: sample files written atomically and the index in JSON lines.

* A sample is written to a temporary file in the same folder (``.<key>.npz.<random>.tmp``),
  flushed and fsynced, then renamed over ``<key>.npz`` (``os.replace``, atomic on POSIX and
  Windows): a reader, or a rerun after a kill, sees the whole file or none. A kill can leave a
  temporary file; the next run removes those (only names of that pattern).
* ``index.jsonl`` holds one JSON object a line. During a run every finished sample appends its
  row (flushed), so a killed run keeps the rows of its finished samples; at the end the index is
  rewritten atomically with one row per sample of the manifest, in manifest order.
"""

from __future__ import annotations

import contextlib
import functools
import json
import os
import re
import tempfile
from collections.abc import Iterator
from pathlib import Path
from typing import IO

from ..errors import ObscuranceError

try:
    import fcntl
except ImportError:  # pragma: no cover - Windows: no lock
    fcntl = None  # type: ignore[assignment]

INDEX = "index.jsonl"
LOCK = ".lock"
STAGING = ".staging"  # samples of a shard not yet written whole (layouts.WebDataset)
_TEMP = re.compile(
    r"^\.[0-9a-f]{32}\.npz\..*\.tmp$|^\.index\.jsonl\..*\.tmp$|^\.shard-[0-9a-f]{16}\.tar\..*\.tmp$"
)


def prepare_folder(out: str | os.PathLike) -> tuple[Path, IO]:
    """Create ``out`` if needed, lock it for this run and remove the temporary files a killed run
    left there. Returns the folder and the lock (an open file: close it to release)."""
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise ObscuranceError(f"--out '{out}' exists and is not a folder", "give a folder path")
    try:
        out.mkdir(parents=True, exist_ok=True)
        lock = open(out / LOCK, "a")  # held for the whole run, closed by it
    except OSError as exc:
        raise ObscuranceError(
            f"cannot write into '{out}' ({exc.strerror})", "choose a writable --out folder"
        ) from None
    if fcntl is not None:  # POSIX: two runs into one folder would remove each other's temp files
        try:
            fcntl.flock(lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            lock.close()
            raise ObscuranceError(
                f"another 'obscurances dataset' run is writing into '{out}'",
                "wait for it to end, or give another --out",
            ) from None
    for folder in (out, out / STAGING):
        for p in folder.iterdir() if folder.is_dir() else ():
            if _TEMP.match(p.name):
                p.unlink(missing_ok=True)
    return out, lock


def sample_path(out: Path, key: str) -> Path:
    return out / f"{key}.npz"


@functools.lru_cache(maxsize=1)
def file_mode() -> int:
    """The mode ``open()`` gives a new file (0o666 less the umask), which ``mkstemp``'s 0o600
    would not: a sample is as readable as render's outputs (issue 23)."""
    mask = os.umask(0o022)
    os.umask(mask)
    return 0o666 & ~mask


@contextlib.contextmanager
def atomic_file(path: Path) -> Iterator[IO[bytes]]:
    """A binary file that becomes ``path`` whole when the block ends (temp file in the same
    folder, fsync, ``os.replace``) or not at all (the temp file is removed on any error)."""
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as f:
            if hasattr(os, "fchmod"):  # POSIX
                os.fchmod(f.fileno(), file_mode())
            yield f
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def write_atomic(path: Path, data: bytes) -> None:
    """``data`` into ``path``: temp file in the same folder, fsync, ``os.replace``."""
    with atomic_file(path) as f:
        f.write(data)


def read_index(out: Path) -> list[dict]:
    """The rows of ``out/index.jsonl``; a line a kill cut short is left out."""
    path = Path(out) / INDEX
    if not path.exists():
        return []
    rows = []
    for line in path.read_text(encoding="utf-8").splitlines():
        try:
            row = json.loads(line)
        except json.JSONDecodeError:
            continue
        if isinstance(row, dict) and "key" in row:
            rows.append(row)
    return rows


class IndexAppender:
    """Appends rows to the index as samples finish (one line each, flushed)."""

    def __init__(self, out: Path):
        path = out / INDEX
        # A kill may have cut the last line short: start the next row on a line of its own.
        cut = path.exists() and path.stat().st_size > 0 and not path.read_bytes().endswith(b"\n")
        self._file = open(path, "a", encoding="utf-8")  # closed in close()
        if cut:
            self._file.write("\n")

    def append(self, row: dict) -> None:
        self._file.write(json.dumps(row, sort_keys=True) + "\n")
        self._file.flush()

    def close(self) -> None:
        self._file.close()


def rewrite_index(out: Path, rows: list[dict]) -> None:
    text = "".join(json.dumps(r, sort_keys=True) + "\n" for r in rows)
    write_atomic(out / INDEX, text.encode("utf-8"))


def remove_if_empty(out: Path) -> None:
    """Remove a folder this run made when it holds no sample (the run failed before its first
    sample, e.g. on a full disk): its lock, index and staging folder go with it, so a failed run
    leaves ``--out`` as it was. A folder holding anything else is kept."""
    ours = {LOCK, INDEX, STAGING}
    try:
        names = {p.name for p in out.iterdir()}
        if names - ours or ((out / STAGING).is_dir() and any((out / STAGING).iterdir())):
            return
        for name in names:
            path = out / name
            path.rmdir() if path.is_dir() else path.unlink()
        out.rmdir()
    except OSError:  # pragma: no cover - gone already, or not ours to remove
        pass
