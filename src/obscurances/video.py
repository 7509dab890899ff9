"""``obscurances animate``: an animated scene rendered frame by frame into a video, a GIF or PNGs.

Every frame is the scene of :meth:`Animation.scene_at(t) <obscurances.animation.Animation>` seen
by :meth:`~obscurances.animation.Animation.camera_at`, at t = start + i / fps, rendered by one
:class:`~obscurances.renderer.Renderer` (so the frames share GL state, and history where the
settings accumulate over time). Where ``--out`` points decides the format:

* ``FILE.mp4``: H.264 through imageio's ffmpeg plugin (imageio-ffmpeg ships an ffmpeg binary in
  its wheel: ``pip install 'obscurances[video]'``), 4:2:0 chroma, so a frame of odd width or
  height is padded by repeating its last column or row.
* ``FILE.gif``: through Pillow, each frame with its own 256-colour palette, dithered. GIF delays
  are whole centiseconds, and Pillow merges identical consecutive frames into one longer frame.
* ``DIR/`` (or a path without a suffix): PNGs ``DIR/frame_0000.png`` …; ``PATTERN.png`` with one
  printf field, e.g. ``frames/f_%03d.png``, names them (ffmpeg's image-sequence convention, so
  ``ffmpeg -i frames/f_%03d.png`` reads them back).

All or nothing: frames are written to a temporary file or folder beside the destination and
moved in only when the last one is done; an error or an interrupt leaves ``--out`` as it was
(an earlier run's file, or an earlier sequence of the same pattern, stays until replaced whole).
A progress bar goes to stderr when it is a terminal.
"""

from __future__ import annotations

import math
import os
import re
import shutil
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from PIL import Image

from .animation import Animation
from .color import to_srgb8
from .errors import ObscuranceError, SettingsError
from .output import _missing_dirs, _remove_dirs, figure3, images, map8, staging_folder
from .progress import progress_bar
from .settings import SSOSettings
from .timing import check_frames

__all__ = ["MAPS", "parse_target", "write_animation"]

#: What each frame shows (``--map``): the lit image, a map, or the Figure 3 panel of all six.
MAPS = ("final", "obscurance", "bleeding", "low", "mid", "high", "panel")
# Maps that only exist at full size when the combination writes the bands (keep_bands).
_NEEDS_BANDS = {"low", "mid", "high", "panel"}

SEQUENCE_PATTERN = "frame_%04d.png"
_FIELD = re.compile(r"%(0?\d*)d")
MAX_FRAMES = 100_000
MAX_FPS = 1000.0
DEFAULT_FPS = 30.0


# ----------------------------------------------------------------------------------------------
# Destinations
# ----------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Target:
    """Where frames go: ``kind`` is "mp4", "gif" or "png"; for "png", ``path`` is the folder and
    ``pattern`` the printf file name of frame i."""

    kind: str
    path: Path
    pattern: str = ""


def parse_target(out: str | os.PathLike) -> Target:
    """The :class:`Target` that ``--out`` names; :class:`ObscuranceError` when none."""
    text = os.fspath(out)
    if not text.strip():  # Path("") is the current folder: frames would land among its files
        raise ObscuranceError("--out is empty", "give e.g. video.mp4, loop.gif or frames/")
    if os.path.islink(text) and not os.path.exists(text):
        raise ObscuranceError(
            f"--out '{text}' is a link to '{os.readlink(text)}', which does not exist",
            "remove the link or choose another --out",
        )
    path = Path(text)
    suffix = path.suffix.lower()
    folder_like = text.endswith(("/", os.sep)) or path.is_dir() or not suffix
    if suffix in (".mp4", ".gif") and not folder_like:
        return Target(suffix[1:], path)
    if suffix == ".png" and not folder_like:
        name = path.name.replace("%%", "")
        if len(_FIELD.findall(name)) != 1 or "%" in _FIELD.sub("", name):
            raise ObscuranceError(
                f"--out '{text}' is a .png name without exactly one frame number field",
                "give a pattern such as frames/f_%04d.png, or a folder such as frames/",
            )
        return Target("png", path.parent, path.name)
    if folder_like:
        if path.exists() and not path.is_dir():
            raise ObscuranceError(f"--out '{text}' exists and is not a folder", "give a folder")
        return Target("png", path, SEQUENCE_PATTERN)
    raise ObscuranceError(
        f"--out '{text}' is not an .mp4, a .gif, a .png pattern or a folder",
        "give e.g. video.mp4, loop.gif, frames/ or frames/f_%04d.png",
    )


def _pattern_regex(pattern: str) -> re.Pattern[str]:
    """The file names a printf pattern produces: its one field as digits, the rest literal."""
    before, _width, after = _FIELD.split(pattern.replace("%%", "\0"), maxsplit=1)

    def literal(text: str) -> str:
        return re.escape(text.replace("\0", "%"))

    return re.compile(literal(before) + r"\d+" + literal(after) + r"\Z")


def _os_error(exc: OSError, where: Path) -> ObscuranceError:
    return ObscuranceError(
        f"cannot write '{where}' ({exc.strerror or exc})",
        "choose a writable --out location with free space",
    )


class _Writer:
    """Frames into a temporary file or folder beside the target, moved in by :meth:`commit`;
    :meth:`abort` removes every trace (the folders it created too)."""

    def __init__(self, target: Target, fps: float):
        self.target, self.fps = target, fps
        dest = target.path if target.kind == "png" else target.path.parent
        self.created = _missing_dirs(dest.absolute())
        home = target.path.parent  # the temporary output lies beside the target: same disk
        if target.kind != "png" and target.path.is_dir():
            raise ObscuranceError(
                f"--out '{target.path}' is a folder", f"give a file name ending in .{target.kind}"
            )
        try:
            home.mkdir(parents=True, exist_ok=True)
            self.tmp = staging_folder(home)
        except OSError as exc:
            _remove_dirs(self.created)
            raise _os_error(exc, home) from None
        self.count = 0

    def append(self, frame: np.ndarray) -> None:
        raise NotImplementedError

    def _finish(self) -> None:
        """Close the temporary output (the encoder's last write)."""

    def commit(self) -> Path:
        try:
            self._finish()
            self._move_in()
        except OSError as exc:
            self.abort()
            raise _os_error(exc, self.target.path) from None
        except BaseException:
            self.abort()
            raise
        shutil.rmtree(self.tmp, ignore_errors=True)
        return self.target.path

    def _move_in(self) -> None:
        raise NotImplementedError

    def abort(self) -> None:
        self._close_quietly()
        shutil.rmtree(self.tmp, ignore_errors=True)  # before the folders that hold it
        _remove_dirs([d for d in self.created if d.exists()])  # a sequence's own may not yet

    def _close_quietly(self) -> None:
        pass


class _FileWriter(_Writer):
    """One file (mp4, gif): written as ``tmp/out.ext``, then ``os.replace``d over the target."""

    def __init__(self, target: Target, fps: float):
        super().__init__(target, fps)
        self.partial = self.tmp / f"partial{target.path.suffix.lower()}"

    def _move_in(self) -> None:
        os.replace(self.partial, self.target.path)


class _Mp4Writer(_FileWriter):
    def __init__(self, target: Target, fps: float):
        self.imageio = require_ffmpeg()
        super().__init__(target, fps)
        self.writer: Any = None

    def append(self, frame: np.ndarray) -> None:
        # H.264 4:2:0 stores chroma per 2 x 2 block: both sides must be even.
        h, w = frame.shape[:2]
        frame = np.pad(frame, ((0, h % 2), (0, w % 2), (0, 0)), mode="edge")
        if self.writer is None:
            self.writer = self.imageio.get_writer(
                self.partial,
                format="FFMPEG",
                mode="I",
                fps=self.fps,
                codec="libx264",
                pixelformat="yuv420p",
                quality=8,  # imageio's 0-10 scale; 8 keeps the obscurance gradients unbanded
                macro_block_size=1,  # the size is made even above; no resizing
                ffmpeg_log_level="quiet",  # its failures are ours to report, in one line
            )
        try:
            self.writer.append_data(frame)
        except OSError:  # imageio's text quotes the whole ffmpeg command: say what happened
            raise OSError(0, f"the encoder stopped; {_free_text(self.tmp)}") from None
        self.count += 1

    def _finish(self) -> None:
        if self.writer is not None:
            self.writer.close()
            self.writer = None
            # imageio-ffmpeg never reads ffmpeg's exit status: a trailer (the moov index) that
            # could not be written, on a full disk, left a file no player opens (issue 23).
            check_mp4(self.partial)

    def _close_quietly(self) -> None:
        try:
            self._finish()
        except Exception:  # the encoder may already be gone; its file is removed anyway
            self.writer = None


class _GifWriter(_FileWriter):
    def __init__(self, target: Target, fps: float):
        super().__init__(target, fps)
        self.frames: list[Image.Image] = []

    def append(self, frame: np.ndarray) -> None:
        # Palette images as they come: a quarter of the memory of RGB frames held to the end.
        self.frames.append(Image.fromarray(frame).quantize(colors=256))
        self.count += 1

    def _finish(self) -> None:
        if not self.frames:
            return
        first, *rest = self.frames
        first.save(
            self.partial,
            save_all=True,
            append_images=rest,
            duration=max(10, round(1000.0 / self.fps)),  # GIF delays are whole centiseconds
            loop=0,
        )
        self.frames = []


class _PngWriter(_Writer):
    """A sequence: every frame into the temporary folder, then moved in together. Files of the
    same pattern already in the folder (an earlier run's frames, maybe more of them) are moved
    aside first and put back if anything fails, so the folder holds one whole sequence."""

    def append(self, frame: np.ndarray) -> None:
        Image.fromarray(frame).save(self.tmp / (self.target.pattern % self.count))
        self.count += 1

    def _move_in(self) -> None:
        folder = self.target.path
        folder.mkdir(parents=True, exist_ok=True)
        match = _pattern_regex(self.target.pattern)
        previous = self.tmp / "previous"
        previous.mkdir()
        old = [p.name for p in folder.iterdir() if match.match(p.name) and p.is_file()]
        moved_old, moved_new = [], []
        try:
            for name in old:
                os.replace(folder / name, previous / name)
                moved_old.append(name)
            for i in range(self.count):
                name = self.target.pattern % i
                os.replace(self.tmp / name, folder / name)
                moved_new.append(name)
        except BaseException:
            for name in moved_new:
                (folder / name).unlink(missing_ok=True)
            for name in moved_old:
                try:
                    os.replace(previous / name, folder / name)
                except OSError:
                    pass
            raise


def _free_text(folder: Path) -> str:
    try:
        free = shutil.disk_usage(folder).free
    except OSError:
        return "its disk cannot be read"
    return "no space left on device" if free < (1 << 20) else f"{free >> 20} MiB free on its disk"


def check_mp4(path: Path) -> None:
    """Raise OSError unless ``path`` is whole MP4 boxes (ISO/IEC 14496-12, 4.2: a 32-bit size,
    or 1 and a 64-bit size after the type; 0 runs to the end) tiling the file, with its 'moov'
    index and its 'mdat' data: what ffmpeg writes last is the index, so a file cut on a full
    disk lacks it or ends inside a box."""
    size, offset, kinds = path.stat().st_size, 0, set()
    with open(path, "rb") as f:
        while offset < size:
            f.seek(offset)
            head = f.read(16)
            if len(head) < 8:
                break
            length, kind = int.from_bytes(head[:4], "big"), head[4:8]
            if length == 1 and len(head) == 16:
                length = int.from_bytes(head[8:16], "big")
            elif length == 0:
                length = size - offset
            if length < 8 or offset + length > size:
                break
            kinds.add(kind)
            offset += length
    if offset != size or not {b"moov", b"mdat"} <= kinds:
        raise OSError(0, f"the video was left incomplete; {_free_text(path.parent)}")


def require_ffmpeg():
    """imageio's v2 API with a working ffmpeg, or the error that says how to get one."""
    try:
        import imageio.v2 as imageio
        import imageio_ffmpeg

        imageio_ffmpeg.get_ffmpeg_exe()
    except (ImportError, RuntimeError) as exc:
        raise ObscuranceError(
            f"writing MP4 needs imageio and imageio-ffmpeg ({exc})",
            "pip install 'obscurances[video]', or write a .gif or PNG frames instead",
        ) from None
    return imageio


def _writer(target: Target, fps: float) -> _Writer:
    return {"mp4": _Mp4Writer, "gif": _GifWriter, "png": _PngWriter}[target.kind](target, fps)


# ----------------------------------------------------------------------------------------------
# Frames
# ----------------------------------------------------------------------------------------------
def _frame_image(renderer: Any, settings: SSOSettings, which: str) -> np.ndarray:
    """(H, W, 3) uint8 of the frame just rendered: sRGB final image, or a factor map as is."""
    from .passes import read_texture

    if which == "final":
        return to_srgb8(read_texture(renderer.texture("final"), 3))
    if which in ("obscurance", "bleeding"):
        combined = read_texture(renderer.texture("combined"))
        covered = read_texture(renderer.texture("position"))[..., 3] > 0  # albedo code: surface
        img = map8(combined[..., 3] if which == "obscurance" else combined[..., :3], covered)
    else:
        maps = renderer.read_maps(settings)
        img = figure3(maps) if which == "panel" else images(maps)[which]
    return img if img.ndim == 3 else np.repeat(img[..., None], 3, axis=2)


def check_timing(frames: int | None, fps: float, start: float) -> None:
    """Raise :class:`SettingsError` for a frame count, rate or start time out of range."""
    check_frames(frames, MAX_FRAMES)
    if not (math.isfinite(fps) and 0.0 < fps <= MAX_FPS):
        raise SettingsError(f"--fps {fps:g} is outside (0, {MAX_FPS:g}]", "give e.g. --fps 30")
    if not math.isfinite(start):
        raise SettingsError(f"--start {start:g} is not a finite time", "give seconds, e.g. 0")


def write_animation(
    animation: Animation,
    out: str | os.PathLike,
    *,
    size: tuple[int, int] = (800, 600),
    frames: int | None = None,
    fps: float = DEFAULT_FPS,
    start: float = 0.0,
    settings: SSOSettings | None = None,
    image: str = "final",
    renderer: Any = None,
    progress: bool = False,
) -> Path:
    """Render ``frames`` frames of ``animation`` at t = start + i / fps and write them to
    ``out`` (an .mp4, a .gif, a folder or a .png pattern; see the module docstring).

    ``frames`` defaults to one loop (``animation.period`` × fps). ``image`` is one of
    :data:`MAPS`. ``progress``: draw a progress bar on stderr (when it is a terminal). Returns
    the written path (the folder for PNGs). Raises :class:`ObscuranceError` for bad input;
    nothing is left at ``out`` on any error.
    """
    from .renderer import Renderer

    check_timing(frames, fps, start)
    if image not in MAPS:
        raise SettingsError(f"unknown --map '{image}'", f"use one of {', '.join(MAPS)}")
    settings = (settings or SSOSettings()).validate()
    count = frames if frames is not None else max(1, round(animation.period * fps))
    target = parse_target(out)
    renderer = renderer or Renderer()
    size = renderer.check_size(size)
    bar = progress_bar(count, "animate", "frame", enabled=progress)
    writer = _writer(target, fps)
    try:
        for i in range(count):
            t = start + i / fps
            renderer.set_scene(animation.scene_at(t))
            renderer.render(
                animation.camera_at(t, size), settings, size, keep_bands=image in _NEEDS_BANDS
            )
            writer.append(_frame_image(renderer, settings, image))
            bar.update(1)
    except OSError as exc:
        writer.abort()
        raise _os_error(exc, target.path) from None
    except BaseException:
        writer.abort()
        raise
    finally:
        bar.close()
    return writer.commit()
