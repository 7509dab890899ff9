"""Compare two frames' maps (SSO against a traced reference, or any two ``maps.npz``).

Metrics, per map, over the pixels covered in **both** frames (``mask = a.mask & b.mask``); an
RGB map counts each channel of each pixel once:

* ``mae``  mean |a − b|;
* ``rmse`` √(mean (a − b)²);
* ``psnr`` 10 log10(1 / mean (a − b)²), data range 1 (``inf`` for identical maps);
* ``bias`` mean (a − b): positive when ``a`` is brighter (less occluded) than ``b``;
* ``ssim`` structural similarity (:func:`skimage.metrics.structural_similarity`, data range 1,
  7×7 uniform window, RGB per channel): both images get the same value (1, open) on every pixel
  outside ``mask``, the full SSIM map is computed (``full=True``) and averaged over ``mask`` pixels
  only. Windows straddling a silhouette therefore see identical background in both images and
  compare only the surface pixels' structure. Images smaller than 7 pixels use the largest odd
  window that fits; ``None`` below 3 pixels.

:func:`write_figures` draws, per map, A | B | signed error A − B (``coolwarm``, symmetric limits
±max |A − B| over the mask, colour bar), titled with the MAE. RGB errors are the channel mean;
pixels outside the mask are drawn in a pale blue-grey (:data:`BACKGROUND`). :func:`compare`
gives the metrics and the same figures as a :class:`Comparison`, which a notebook displays.
"""

from __future__ import annotations

import functools
import io
import json
import math
import os
import zipfile
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from PIL import Image

from .errors import ObscuranceError, SettingsError
from .extras import require
from .maps import Picture

MAP_NAMES: tuple[str, ...] = ("low", "mid", "high", "obscurance", "obscurance_rgb")
SSIM_WINDOW = 7


def load_maps(source: Any, label: str = "maps") -> dict[str, np.ndarray]:
    """Arrays of a frame from a path to an ``.npz``, an ``NpzFile``, a mapping, or any object
    with an ``arrays()`` method (:class:`~obscurances.renderer.Maps`,
    :class:`~obscurances.trace.Reference`)."""
    if isinstance(source, (str, os.PathLike)):
        path = Path(source)
        try:
            os.stat(path)
        except FileNotFoundError:
            pass
        except OSError as exc:  # EACCES on a folder above it: Path.is_file would raise it
            raise ObscuranceError(
                f"cannot reach {label} file '{path}' ({exc.strerror or exc})",
                "check the permissions of the file and of the folders above it",
            ) from None
        if not path.is_file():
            what = (
                "is a folder"
                if path.is_dir()
                else "is not a file"
                if path.exists()
                else ("does not exist")
            )
            raise ObscuranceError(
                f"{label} file '{path}' {what}", "give the path of a maps.npz or reference.npz"
            )
        try:
            if zipfile.is_zipfile(path):
                _check_members(path, label)
            loaded = np.load(path, allow_pickle=False)
            if not isinstance(loaded, np.lib.npyio.NpzFile):  # a .npy array
                raise ValueError("a single .npy array")
            with loaded as npz:
                return {k: npz[k] for k in npz.files}
        except (OSError, ValueError, EOFError, zipfile.BadZipFile) as exc:
            reason = str(exc) if isinstance(exc, ValueError) else type(exc).__name__
            raise ObscuranceError(
                f"{label} file '{path}' is not a readable .npz ({reason})",
                "give a maps.npz or reference.npz written by obscurances",
            ) from None
    if hasattr(source, "arrays") and callable(source.arrays):
        return dict(source.arrays())
    if hasattr(source, "files") and hasattr(source, "__getitem__"):  # NpzFile
        return {k: source[k] for k in source.files}
    if isinstance(source, Mapping):
        return dict(source)
    raise ObscuranceError(
        f"cannot read {label} from a {type(source).__name__}",
        "pass a .npz path, an NpzFile, a dict of arrays or a Maps",
    )


def _check_members(path: Path, label: str) -> None:
    """Refuse an .npz whose arrays declare more bytes than they hold, from their headers and
    before anything is allocated (issue 23: a 494-byte file declaring (100000, 100000) made
    NumPy allocate 37 GiB and fail with a traceback). The header format is NumPy's NEP 1 (the
    .npy format, versions 1 to 3); a member's stored size is its zip entry's uncompressed size."""
    fmt = np.lib.format
    with zipfile.ZipFile(path) as archive:
        for info in archive.infolist():
            if not info.filename.endswith(".npy"):
                continue
            with archive.open(info) as f:
                version = fmt.read_magic(f)
                read = fmt.read_array_header_1_0 if version == (1, 0) else fmt.read_array_header_2_0
                shape, _fortran, dtype = read(f)
                holds = info.file_size - f.tell()
            declared = math.prod(int(n) for n in shape) * dtype.itemsize
            if declared > holds:
                raise ObscuranceError(
                    f"{label} file '{path}': array '{info.filename[:-4]}' declares shape "
                    f"{tuple(shape)} ({declared / 2**30:.3g} GiB) but holds {max(holds, 0)} bytes",
                    "the file is cut short or forged; give a maps.npz or reference.npz written "
                    "by obscurances",
                )


def _pair(a: Any, b: Any, names: Sequence[str]) -> tuple[dict, dict, np.ndarray]:
    a, b = load_maps(a, "A"), load_maps(b, "B")
    for label, m in (("A", a), ("B", b)):
        missing = [k for k in ("mask", *names) if k not in m]
        if missing:
            raise ObscuranceError(
                f"{label} has no '{missing[0]}' array",
                "give maps.npz or reference.npz files written by obscurances",
            )
    for label, m in (("A", a), ("B", b)):
        for name in ("mask", *names):
            arr = np.asarray(m[name])
            if arr.dtype.kind not in "biuf" or arr.ndim not in (2, 3):
                raise ObscuranceError(
                    f"{label}'s '{name}' is not an image of numbers "
                    f"(dtype {arr.dtype}, shape {arr.shape})",
                    "give maps.npz or reference.npz files written by obscurances",
                )
    ma, mb = np.asarray(a["mask"], bool), np.asarray(b["mask"], bool)
    if ma.shape != mb.shape:
        raise SettingsError(
            f"A is {ma.shape[1]}x{ma.shape[0]} but B is {mb.shape[1]}x{mb.shape[0]} "
            f"(mask shapes {ma.shape} and {mb.shape})",
            "compare maps rendered at the same --size",
        )
    for name in names:
        sa, sb = np.shape(a[name]), np.shape(b[name])
        if sa != sb or sa[:2] != ma.shape:
            raise SettingsError(
                f"map '{name}' has shape {sa} in A and {sb} in B (masks {ma.shape})",
                "compare maps rendered at the same --size",
            )
    mask = ma & mb
    if not mask.any():
        raise SettingsError("A and B have no covered pixel in common", "compare the same view")
    for label, m in (("A", a), ("B", b)):
        for name in names:
            if not np.isfinite(np.asarray(m[name], np.float64)[mask]).all():
                raise SettingsError(  # NaN would compare as a perfect match (psnr "inf")
                    f"map '{name}' of {label} has NaN or infinite values on covered pixels",
                    "compare maps of a finished render (a NaN map is a broken one)",
                )
    return a, b, mask


def ssim_masked(a: np.ndarray, b: np.ndarray, mask: np.ndarray) -> float | None:
    """SSIM of two [0, 1] maps averaged over ``mask`` (see the module docstring)."""
    structural_similarity = require("skimage.metrics", "reference", "SSIM").structural_similarity

    h, w = mask.shape
    win = min(SSIM_WINDOW, h, w)
    win -= 1 - win % 2  # odd
    if win < 3:
        return None
    rgb = a.ndim == 3
    cover = mask[:, :, None] if rgb else mask
    a = np.where(cover, a, 1.0).astype(np.float64)
    b = np.where(cover, b, 1.0).astype(np.float64)
    _, smap = structural_similarity(
        a, b, data_range=1.0, win_size=win, full=True, channel_axis=2 if rgb else None
    )
    if rgb:
        smap = smap.mean(axis=2)
    return float(smap[mask].mean())


def map_metrics(a: np.ndarray, b: np.ndarray, mask: np.ndarray) -> dict[str, float | None]:
    """MAE, RMSE, PSNR, SSIM and bias of two maps over ``mask``."""
    a = np.asarray(a, np.float64)
    b = np.asarray(b, np.float64)
    diff = (a - b)[mask]
    mse = float(np.mean(diff**2))
    return {
        "mae": float(np.mean(np.abs(diff))),
        "rmse": math.sqrt(mse),
        "psnr": 10.0 * math.log10(1.0 / mse) if mse > 0 else math.inf,
        "ssim": ssim_masked(a, b, mask),
        "bias": float(np.mean(diff)),
    }


def compare_maps(a: Any, b: Any, names: Sequence[str] = MAP_NAMES) -> dict[str, dict]:
    """Per map name: ``{"mae", "rmse", "psnr", "ssim", "bias"}`` of A against B (A − B), plus
    ``"pixels"`` (the common mask's size). A and B: paths, NpzFiles, dicts or Maps."""
    return _metrics(*_pair(a, b, names), names)


def _metrics(a: Mapping, b: Mapping, mask: np.ndarray, names: Sequence[str]) -> dict[str, dict]:
    return {n: {**map_metrics(a[n], b[n], mask), "pixels": int(mask.sum())} for n in names}


def _json_safe(value: Any) -> Any:
    if isinstance(value, dict):
        return {k: _json_safe(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_json_safe(v) for v in value]
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return "inf" if value > 0 else ("-inf" if value < 0 else None)
    return value


def to_json(metrics: dict, **extra: Any) -> str:
    """Metrics as strict JSON (an infinite PSNR becomes the string "inf")."""
    return json.dumps(_json_safe({**extra, **metrics}), indent=2)


def write_figures(
    a: Any,
    b: Any,
    out_dir: str | os.PathLike,
    names: Sequence[str] = MAP_NAMES,
    labels: tuple[str, str] = ("A", "B"),
) -> list[Path]:
    """One PNG per map, ``<out_dir>/<name>_compare.png``: A | B | signed error A − B."""
    require("matplotlib", "reference", "the comparison figures")  # before any work
    from .output import write_files

    a, b, mask = _pair(a, b, names)

    def figure(name: str, path: Path) -> None:
        _figure(a, b, mask, name, labels).savefig(path, format="png")

    # All or nothing, through the package's one writer: a full disk leaves no truncated PNG.
    writers = {f"{name}_compare.png": functools.partial(figure, name) for name in names}
    return write_files(out_dir, writers)


def _figure(a: Mapping, b: Mapping, mask: np.ndarray, name: str, labels: tuple[str, str]):
    """The matplotlib Figure of map ``name``: A | B | signed error A − B with its colour bar,
    titled with the MAE (the figure :func:`write_figures` writes and :class:`Comparison` shows)."""
    require("matplotlib", "reference", "the comparison figures")
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    h, w = mask.shape
    ia = _on_background(np.clip(np.asarray(a[name], np.float64), 0, 1), mask)
    ib = _on_background(np.clip(np.asarray(b[name], np.float64), 0, 1), mask)
    diff = np.asarray(a[name], np.float64) - np.asarray(b[name], np.float64)
    if diff.ndim == 3:
        diff = diff.mean(axis=2)
    diff = np.where(mask, diff, np.nan)
    mae = float(np.mean(np.abs(np.asarray(a[name], np.float64) - b[name])[mask]))
    lim = max(float(np.nanmax(np.abs(diff))), 1e-6)
    fig = Figure(figsize=(3 * 4.0, 4.0 * h / w + 0.8), dpi=100, layout="constrained")
    FigureCanvasAgg(fig)
    axes = fig.subplots(1, 3)
    gray = {"cmap": _gray(), "vmin": 0.0, "vmax": 1.0} if ia.ndim == 2 else {}
    axes[0].imshow(ia, **gray)
    axes[0].set_title(f"{labels[0]}: {name}")
    axes[1].imshow(ib, **gray)
    axes[1].set_title(f"{labels[1]}: {name}")
    im = axes[2].imshow(diff, cmap=_coolwarm(), vmin=-lim, vmax=lim)
    axes[2].set_title(f"{labels[0]} − {labels[1]}\nMAE {mae:.4f}")
    fig.colorbar(im, ax=axes[2], shrink=0.8)
    for ax in axes:
        ax.set_xticks([])
        ax.set_yticks([])
    return fig


class Comparison:
    """A against B, for a notebook: :attr:`metrics` as :func:`compare_maps` gives them, and
    the A | B | error figure of :func:`write_figures`, which the comparison displays as PNG
    (IPython's ``_repr_png_``: the ``shown`` map's figure; :meth:`show` gives another map's).
    ``str()`` is :func:`format_table`. Made by :func:`compare`."""

    def __init__(self, a: Any, b: Any, names: Sequence[str], labels: tuple[str, str]):
        self.names, self.labels = tuple(names), labels
        self._a, self._b, self._mask = _pair(a, b, self.names)
        self.metrics = _metrics(self._a, self._b, self._mask, self.names)
        self.shown = "obscurance" if "obscurance" in self.names else self.names[0]

    def show(self, name: str | None = None) -> Picture:
        """The figure of map ``name`` (default :attr:`shown`) as a picture (PNG in a cell)."""
        name = self.shown if name is None else name
        if name not in self.names:
            raise SettingsError(
                f"map '{name}' was not compared", f"use one of {', '.join(self.names)}"
            )
        buf = io.BytesIO()
        _figure(self._a, self._b, self._mask, name, self.labels).savefig(buf, format="png")
        return Picture(np.asarray(Image.open(buf).convert("RGB")))

    def _repr_png_(self) -> bytes:
        return self.show()._repr_png_()

    def __str__(self) -> str:
        return format_table(self.metrics)


def compare(
    a: Any, b: Any, names: Sequence[str] = MAP_NAMES, labels: tuple[str, str] = ("A", "B")
) -> Comparison:
    """A :class:`Comparison` of A against B (paths, NpzFiles, dicts, :class:`Maps` or a
    :class:`~obscurances.trace.Reference`): its metrics, and its figure in a notebook."""
    return Comparison(a, b, names, labels)


BACKGROUND = (0.80, 0.85, 0.93)  # figure colour of pixels outside the mask (an open map is white)


def _on_background(img: np.ndarray, mask: np.ndarray) -> np.ndarray:
    if img.ndim == 3:
        return np.where(mask[:, :, None], img, BACKGROUND)
    return np.ma.masked_array(img, ~mask)


def _gray():
    from matplotlib import colormaps

    return colormaps["gray"].with_extremes(bad=BACKGROUND)


def _coolwarm():
    from matplotlib import colormaps

    return colormaps["coolwarm"].with_extremes(bad=BACKGROUND)


def format_table(metrics: dict) -> str:
    """The metrics as an aligned text table, one row per map (bias = mean(A - B))."""
    cols = ("mae", "rmse", "psnr", "ssim", "bias")
    lines = [f"{'map':16} {'MAE':>8} {'RMSE':>8} {'PSNR dB':>8} {'SSIM':>8} {'bias':>9}"]
    for name, m in metrics.items():
        cells = []
        for c in cols:
            v = m.get(c)
            if v is None:
                cells.append(f"{'-':>{9 if c == 'bias' else 8}}")
            elif c == "bias":
                cells.append(f"{v:+9.4f}")
            elif c == "psnr":
                cells.append(f"{v:8.2f}" if math.isfinite(v) else f"{'inf':>8}")
            else:
                cells.append(f"{v:8.4f}")
        lines.append(f"{name:16} " + " ".join(cells))
    pixels = next(iter(metrics.values()), {}).get("pixels")
    lines.append(f"over {pixels:,} pixels covered in both; bias > 0: A brighter than B")
    return "\n".join(lines)
