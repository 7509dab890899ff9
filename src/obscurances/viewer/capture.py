"""What the viewer writes: the window as a PNG (``--screenshot``, a replay's ``screenshot``) and,
on F12, a folder of the frame's maps beside the window's image."""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import ObscuranceError


def save_png(image: np.ndarray | None, path: Path) -> None:
    from PIL import Image

    if image is None:
        raise ObscuranceError(
            f"nothing to write to '{path}': the window has no pixels", "give the window a size"
        )
    try:
        if path.parent != Path(""):
            path.parent.mkdir(parents=True, exist_ok=True)
        Image.fromarray(image).save(path)
    except OSError as exc:
        raise ObscuranceError(
            f"cannot write screenshot '{path}' ({exc.strerror or exc})",
            "choose a writable path",
        ) from None


def write_f12(maps: Any, image: np.ndarray, screenshot: Path | None) -> Path:
    """``render``'s outputs of ``maps`` plus ``window.png`` into a new folder named after the
    screenshot (or ``view``) and the time, beside the screenshot (or in the working folder)."""
    from PIL import Image

    from ..output import write_outputs

    base = screenshot.parent if screenshot else Path.cwd()
    stem = screenshot.stem if screenshot else "view"
    folder = base / f"{stem}-{time.strftime('%Y%m%d-%H%M%S')}"
    n = 2
    while folder.exists():
        folder = base / f"{stem}-{time.strftime('%Y%m%d-%H%M%S')}-{n}"
        n += 1
    write_outputs(maps, folder)
    try:
        Image.fromarray(image).save(folder / "window.png")
    except OSError as exc:
        raise ObscuranceError(
            f"cannot write '{folder}/window.png' ({exc.strerror or exc})",
            "choose a writable folder",
        ) from None
    return folder
