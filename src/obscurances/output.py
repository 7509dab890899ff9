"""Writing a frame's files: PNGs, the Figure 3 panel and ``maps.npz``, all or nothing.

Files are first written into a temporary folder beside ``out`` and moved in only when every one
of them was written, so an error never leaves half an output behind.

PNG encodings: ``final.png`` is the lit image sRGB-encoded for display; the obscurance maps
(``low``, ``mid``, ``high``, ``obscurance``, ``bleeding``) are multiplicative factors in [0, 1]
and are written as they are (value × 255), like every AO map, so 50 % grey means half the
ambient light.
"""

from __future__ import annotations

import os
import shutil
import tempfile
from pathlib import Path

import numpy as np
from PIL import Image, ImageDraw, ImageFont

from .color import to_srgb8
from .errors import ObscuranceError
from .renderer import Maps

PNG_NAMES = ("final", "obscurance", "low", "mid", "high", "bleeding", "panel")


def factor8(x: np.ndarray) -> np.ndarray:
    """A [0, 1] factor map to uint8 without gamma."""
    return np.round(np.clip(x, 0.0, 1.0) * 255.0).astype(np.uint8)


def images(maps: Maps) -> dict[str, np.ndarray]:
    """The uint8 images of a frame, keyed by file stem (without the panel)."""
    return {
        "final": to_srgb8(maps.final),
        "obscurance": factor8(maps.obscurance),
        "low": factor8(maps.low),
        "mid": factor8(maps.mid),
        "high": factor8(maps.high),
        "bleeding": factor8(maps.obscurance_rgb),
    }


def _font(size: int) -> ImageFont.ImageFont:
    try:
        return ImageFont.load_default(size=size)
    except TypeError:  # Pillow < 10.1 has one fixed-size bitmap font
        return ImageFont.load_default()


def panel(
    tiles: list[tuple[str, np.ndarray]], columns: int = 3, max_width: int = 1800
) -> np.ndarray:
    """Labelled tiles in a grid (the paper's Figure 3 layout), as an (H, W, 3) uint8 image."""
    h, w = tiles[0][1].shape[:2]
    scale = min(1.0, max_width / (columns * w))
    tw, th = max(1, round(w * scale)), max(1, round(h * scale))
    label_h = max(14, th // 12)
    rows = (len(tiles) + columns - 1) // columns
    canvas = Image.new("RGB", (columns * tw, rows * (th + label_h)), (255, 255, 255))
    draw = ImageDraw.Draw(canvas)
    font = _font(int(label_h * 0.75))
    for i, (label, img) in enumerate(tiles):
        rgb = img if img.ndim == 3 else np.repeat(img[:, :, None], 3, axis=2)
        tile = Image.fromarray(rgb).resize((tw, th), Image.Resampling.LANCZOS)
        x, y = (i % columns) * tw, (i // columns) * (th + label_h)
        canvas.paste(tile, (x, y + label_h))
        draw.text((x + 4, y + label_h * 0.1), label, fill=(0, 0, 0), font=font)
    return np.asarray(canvas)


def figure3(maps: Maps) -> np.ndarray:
    """low | mid | high on top, combined | with bleeding | final below."""
    im = images(maps)
    return panel(
        [
            ("low frequency", im["low"]),
            ("mid frequency", im["mid"]),
            ("high frequency", im["high"]),
            ("combined obscurance", im["obscurance"]),
            ("with colour bleeding", im["bleeding"]),
            ("final", im["final"]),
        ]
    )


def _missing_dirs(path: Path) -> list[Path]:
    """``path`` and those of its ancestors that do not exist yet, deepest first."""
    missing = []
    while not path.exists() and path != path.parent:
        missing.append(path)
        path = path.parent
    return missing


def write_outputs(maps: Maps, out: str | os.PathLike) -> list[Path]:
    """Write ``final.png`` … ``panel.png`` and ``maps.npz`` into ``out``; returns their paths.

    All or nothing: on any failure the folders this call created are removed again and files of
    an earlier run in ``out`` are put back, so ``out`` is left as it was found.
    """
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise ObscuranceError(f"--out '{out}' exists and is not a folder", "give a folder path")
    created = _missing_dirs(out.absolute())
    parent = out.parent if out.parent != Path("") else Path(".")
    try:
        parent.mkdir(parents=True, exist_ok=True)
        tmp = Path(tempfile.mkdtemp(prefix=".obscurances-", dir=parent))
    except OSError as exc:
        _remove_dirs(created)
        raise ObscuranceError(
            f"cannot write to '{parent}' ({exc.strerror or exc})", "choose a writable --out folder"
        ) from None
    written: list[str] = []
    moved: list[str] = []
    backups: dict[str, Path] = {}
    try:
        pngs = {**images(maps), "panel": figure3(maps)}
        for stem, img in pngs.items():
            Image.fromarray(img).save(tmp / f"{stem}.png")
            written.append(f"{stem}.png")
        np.savez_compressed(tmp / "maps.npz", **maps.arrays())
        written.append("maps.npz")
        out.mkdir(parents=True, exist_ok=True)
        (tmp / "previous").mkdir()
        for name in written:
            if (out / name).exists():  # an earlier run's file: kept until every new one is in
                os.replace(out / name, tmp / "previous" / name)
                backups[name] = tmp / "previous" / name
            os.replace(tmp / name, out / name)
            moved.append(name)
    except BaseException as exc:
        for name in moved:
            (out / name).unlink(missing_ok=True)
        for name, backup in backups.items():
            try:
                os.replace(backup, out / name)
            except OSError:
                pass
        shutil.rmtree(tmp, ignore_errors=True)  # before the folders that hold it
        _remove_dirs(created)
        if isinstance(exc, OSError):
            raise ObscuranceError(
                f"cannot write the outputs into '{out}' ({exc.strerror or exc})",
                "choose a writable --out folder with free space",
            ) from None
        raise
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return [out / n for n in written]


def _remove_dirs(dirs: list[Path]) -> None:
    """Remove the (empty) folders this call created, deepest first."""
    for d in dirs:
        try:
            d.rmdir()
        except OSError:
            break
