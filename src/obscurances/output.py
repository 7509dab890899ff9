"""Writing a frame's files: PNGs, the Figure 3 panel and ``maps.npz``, all or nothing.

:func:`write_files` is the package's one writer of output folders (renders, references,
comparison figures): every file is written and flushed in a staging folder, then moved in, so
an error, a full disk, Ctrl-C or SIGTERM never leaves half an output behind, and two writers on
one folder take turns. :func:`check_out` refuses a bad ``--out`` before any work.

PNG encodings: ``final.png`` is the lit image sRGB-encoded for display; the obscurance maps
(``low``, ``mid``, ``high``, ``obscurance``, ``bleeding``) are multiplicative factors in [0, 1]
and are written as they are (value × 255), like every AO map, so 50 % grey means half the
ambient light. Their background (pixels no surface covers) is :data:`MAP_BACKGROUND8`, a pale
blue-grey: not white, the value of "fully open", so open surfaces keep their outlines.
"""

from __future__ import annotations

import contextlib
import errno
import functools
import os
import re
import shutil
import signal
import stat
import tempfile
import threading
from collections.abc import Callable, Iterable, Iterator, Mapping
from pathlib import Path

import numpy as np
from PIL import Image

from .errors import ObscuranceError, Terminated, display, raise_terminated
from .exr import write_exr

# The pictures of a frame are drawn in maps.py, below this module, so that a Maps shows itself
# in a notebook with them (Maps._repr_png_); output.py writes them, and keeps their names for
# the callers that import them from here (redundant aliases: re-exports).
from .maps import MAP_BACKGROUND8 as MAP_BACKGROUND8
from .maps import Maps, figure3, images
from .maps import factor8 as factor8
from .maps import map8 as map8
from .maps import panel as panel

try:
    import fcntl
except ImportError:  # pragma: no cover - Windows: writers on one folder do not take turns
    fcntl = None  # type: ignore[assignment]

PNG_NAMES = ("final", "obscurance", "low", "mid", "high", "bleeding", "panel")


def _missing_dirs(path: Path) -> list[Path]:
    """``path`` and those of its ancestors that do not exist yet, deepest first."""
    missing = []
    while not path.exists() and path != path.parent:
        missing.append(path)
        path = path.parent
    return missing


def _remove_dirs(dirs: list[Path]) -> None:
    """Remove the (empty) folders this call created, deepest first."""
    for d in dirs:
        try:
            d.rmdir()
        except OSError:
            break


def write_outputs(
    maps: Maps, out: str | os.PathLike, written: Callable[[str], None] | None = None
) -> list[Path]:
    """Write ``final.png`` … ``panel.png``, ``maps.npz`` and ``maps.exr`` (every float map as
    one multi-layer OpenEXR, :mod:`obscurances.exr`) into ``out``; returns their paths.

    All or nothing, through :func:`write_files` (``written(name)`` after each file).
    """
    return write_files(out, output_writers(maps), written)


def output_writers(maps: Maps) -> dict[str, Callable[[Path], None]]:
    """The files of :func:`write_outputs`, as :func:`write_files` writers."""
    writers = png_writers(maps)
    writers["maps.npz"] = lambda path: np.savez_compressed(path, **maps.arrays())
    writers["maps.exr"] = functools.partial(write_exr, maps)
    return writers


def png_writers(maps: Maps) -> dict[str, Callable[[Path], None]]:
    """The PNGs of a frame as :func:`write_files` writers, keyed by file name."""
    pngs = {**images(maps), "panel": figure3(maps)}
    return {f"{stem}.png": functools.partial(_save_png, img) for stem, img in pngs.items()}


def _save_png(img: np.ndarray, path: Path) -> None:
    Image.fromarray(img).save(path, format="PNG")


def check_out(out: str | os.PathLike, names: Iterable[str] = ()) -> Path:
    """Refuse, before any work, an ``--out`` that could not take the files ``names``: a path that
    is a file, cannot be reached or written, or holds a folder named like one of the outputs
    (which would have been replaced, and with it the user's files), an empty path (which
    reads as the current folder), or a link to nothing (which fails only at the end)."""
    if not os.fspath(out).strip():
        raise ObscuranceError("--out is empty", "give a folder path, e.g. --out out")
    out = Path(out)
    try:
        st = os.stat(out)
    except FileNotFoundError:
        st = None
        if os.path.islink(out):
            raise ObscuranceError(
                f"--out '{display(out)}' is a link to '{display(os.readlink(out))}', which "
                "does not exist",
                "create the folder it points to, remove the link, or choose another --out",
            ) from None
    except OSError as exc:
        raise _cannot(out, exc) from None
    if st is not None and not stat.S_ISDIR(st.st_mode):
        raise ObscuranceError(
            f"--out '{display(out)}' exists and is not a folder", "give a folder path"
        )
    home = out if st is not None else _nearest_existing(out.absolute())
    if not os.path.isdir(home):
        raise ObscuranceError(
            f"--out '{display(out)}' lies under '{display(home)}', which is not a folder",
            "give a folder path",
        )
    if not os.access(home, os.W_OK | os.X_OK):
        raise ObscuranceError(
            f"cannot write into '{display(home)}' (permission denied or read-only)",
            "choose a writable --out folder",
        )
    for name in names:
        if os.path.isdir(out / name):
            raise ObscuranceError(
                f"'{display(out / name)}' is a folder, where an output file goes",
                "move that folder away or choose another --out",
            )
    return out


def check_reachable(path: str | os.PathLike) -> Path:
    """``path`` if it can be looked at (it need not exist); one line when a folder on the way
    cannot be entered (EACCES), where ``Path.exists`` and ``is_dir`` would raise."""
    path = Path(path)
    try:
        os.stat(path)
    except (FileNotFoundError, NotADirectoryError):
        pass
    except OSError as exc:
        raise _cannot(path, exc) from None
    return path


def _nearest_existing(path: Path) -> Path:
    try:
        while not path.exists() and path != path.parent:
            path = path.parent
    except OSError as exc:
        raise _cannot(path, exc) from None
    return path


def _cannot(path: Path, exc: OSError) -> ObscuranceError:
    return ObscuranceError(
        f"cannot reach '{display(path)}' ({exc.strerror or exc})",
        "check that path and the permissions of the folders on it, or choose another --out",
    )


def write_files(
    out: str | os.PathLike,
    writers: Mapping[str, Callable[[Path], None]],
    written: Callable[[str], None] | None = None,
) -> list[Path]:
    """The package's one output writer: ``writers[name](path)`` writes the file ``name``; every
    file lands in the folder ``out`` or none does. Returns the paths written; ``written(name)``
    is called as each file is staged (a progress bar's step).

    * Each file is written into a staging folder inside ``out`` (the same file system), flushed
      to disk (fsync), then moved in with ``os.replace``; an earlier run's file is kept aside
      until every new one is in, and put back on any failure, so ``out`` is left as it was.
    * Writers on one ``out`` take turns (an exclusive ``flock`` on the folder): one writer's
      rollback never touches another's files.
    * SIGTERM in here is handled like Ctrl-C (rolled back, then KeyboardInterrupt), and
      neither interrupts the rollback itself; a folder named like an output is refused
      (:func:`check_out`), never replaced.
    """
    out = check_out(out, writers)
    created = _missing_dirs(out.absolute())
    with _terminate_as_interrupt():
        try:
            lock = _lock(out)
        except OSError as exc:
            _remove_dirs(created)
            raise _write_error(out, exc) from None
        try:
            check_out(out, writers)  # again under the lock: another writer may have changed it
            return _write_locked(out, writers, created, written)
        finally:
            os.close(lock)


def _lock(out: Path) -> int:
    """Create ``out`` and hold an exclusive flock on it (retried if it was removed meanwhile)."""
    while True:
        out.mkdir(parents=True, exist_ok=True)
        fd = os.open(out, os.O_RDONLY)
        if fcntl is not None:
            fcntl.flock(fd, fcntl.LOCK_EX)
        try:
            same = os.path.samestat(os.fstat(fd), os.stat(out))
        except FileNotFoundError:
            same = False
        if same:
            return fd
        os.close(fd)  # another writer removed the folder it had created: make it again


def _write_locked(
    out: Path, writers: Mapping[str, Callable[[Path], None]], created, written=None
) -> list:
    moved: list[str] = []
    backups: dict[str, Path] = {}
    tmp = None
    try:
        tmp = staging_folder(out)
        for name, write in writers.items():
            try:
                write(tmp / name)
            except (OSError, ObscuranceError):
                raise
            except Exception as exc:  # an encoder's own error (a path it cannot take, ...)
                raise ObscuranceError(
                    f"cannot write '{name}' into '{display(out)}' ({type(exc).__name__}: "
                    f"{' '.join(str(exc).split())[:160]})",
                    "choose another --out (a plain name of ASCII letters works everywhere)",
                ) from None
            _fsync(tmp / name)
            if written is not None:
                written(name)
        (tmp / "previous").mkdir()
        for name in writers:
            if os.path.lexists(out / name):  # an earlier run's file: kept until all are in
                _keep(out / name, tmp / "previous" / name)
                backups[name] = tmp / "previous" / name
            os.replace(tmp / name, out / name)  # atomic: the name is never missing
            moved.append(name)
        _fsync(out)
    except BaseException as exc:
        with _signals_deferred():
            for name in moved:
                with contextlib.suppress(OSError):
                    if name in backups:
                        os.replace(backups[name], out / name)
                    else:
                        (out / name).unlink()
            if tmp is not None:
                shutil.rmtree(tmp, ignore_errors=True)  # before the folders that hold it
            _remove_dirs(created)
        if isinstance(exc, OSError):
            raise _write_error(out, exc) from None
        raise
    shutil.rmtree(tmp, ignore_errors=True)
    return [out / n for n in writers]


_STAGING = re.compile(r"\.obscurances-(\d+)-")


def staging_folder(home: Path) -> Path:
    """A new staging folder in ``home``, named after this process (``.obscurances-PID-*``),
    once the staging folders of processes that died there (SIGKILL, a power cut) are removed:
    the next run into a folder cleans up after a dead one (issue 23)."""
    remove_dead_staging(home)
    return Path(tempfile.mkdtemp(prefix=f".obscurances-{os.getpid()}-", dir=home))


def remove_dead_staging(home: Path) -> list[Path]:
    """Remove the ``.obscurances-PID-*`` folders in ``home`` whose process is gone; returns
    them. A live writer's (another PID that exists) is left alone."""
    removed = []
    try:
        entries = list(os.scandir(home))
    except OSError:
        return removed
    for entry in entries:
        m = _STAGING.match(entry.name)
        if m and int(m.group(1)) != os.getpid() and not _alive(int(m.group(1))):
            if entry.is_dir(follow_symlinks=False):
                shutil.rmtree(entry.path, ignore_errors=True)
                removed.append(Path(entry.path))
    return removed


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except (PermissionError, OverflowError, OSError):
        return True  # another user's process, or a number we cannot ask about: keep it
    return True


def _keep(path: Path, backup: Path) -> None:
    """A second name for an earlier run's file (a hard link; a copy where links are refused),
    so it can be put back while ``path`` itself is replaced atomically."""
    try:
        os.link(path, backup, follow_symlinks=False)
    except OSError:
        shutil.copy2(path, backup, follow_symlinks=False)


def _write_error(out: Path, exc: OSError) -> ObscuranceError:
    return ObscuranceError(
        f"cannot write the outputs into '{display(out)}' ({exc.strerror or exc})",
        "choose a writable --out folder with free space",
    )


def _fsync(path: Path) -> None:
    """Flush a file (or a folder's entries) to disk, so a crash cannot leave it half there."""
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    except OSError as exc:
        if exc.errno not in (errno.EINVAL, errno.ENOTSUP):  # file systems without fsync
            raise
    finally:
        os.close(fd)


def _main_thread() -> bool:
    return threading.current_thread() is threading.main_thread()


@contextlib.contextmanager
def _terminate_as_interrupt() -> Iterator[None]:
    """SIGTERM raises KeyboardInterrupt in here, so a write is rolled back, not cut short."""
    if not _main_thread() or signal.getsignal(signal.SIGTERM) is None:
        yield  # None: a handler Python did not install, which it could not put back
        return

    previous = signal.signal(signal.SIGTERM, raise_terminated)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


@contextlib.contextmanager
def _signals_deferred() -> Iterator[None]:
    """SIGINT and SIGTERM wait until the block (a rollback) is done, then raise."""
    kinds = (signal.SIGINT, signal.SIGTERM)
    if not _main_thread() or any(signal.getsignal(s) is None for s in kinds):
        yield
        return
    pending: list[int] = []
    previous = {s: signal.signal(s, lambda signum, frame: pending.append(signum)) for s in kinds}
    try:
        yield
    finally:
        for s, h in previous.items():
            signal.signal(s, h)
    if pending:
        raise Terminated if signal.SIGTERM in pending else KeyboardInterrupt
