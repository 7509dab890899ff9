"""What one frame reads back: :class:`Maps`, in the layout of ``maps.npz``, and its pictures.

The pictures are the ones ``render`` writes (``output.py`` saves them): each map as a uint8
image (:func:`images`), the paper's Figure 3 layout (:func:`figure3`, ``panel.png``) and one map
with its colour scale (:meth:`Maps.show`). A :class:`Maps` shows itself in a notebook as its
panel (IPython's ``_repr_png_`` display protocol: plain PNG, no extra package).

PNG encodings: ``final`` is the lit image sRGB-encoded for display; the obscurance maps
(``low``, ``mid``, ``high``, ``obscurance``, ``bleeding``) are multiplicative factors in [0, 1]
drawn as they are (value × 255), like every AO map, so 50 % grey means half the ambient light.
Their background (pixels no surface covers) is :data:`MAP_BACKGROUND8`.
"""

from __future__ import annotations

import io
from dataclasses import dataclass, field, fields

import numpy as np
from PIL import Image, ImageDraw, ImageFont

from .color import to_srgb8
from .errors import SettingsError


@dataclass(eq=False)
class Maps:
    """One frame's maps, top row first, in the layout of ``maps.npz``.

    position : (H, W, 3) float32 camera-space position (x right, y up, −z forward), 0 on background.
    normal : (H, W, 3) float32 unit camera-space normal facing the camera, 0 on background.
    albedo : (H, W, 3) float32 linear diffuse colour, 0 on background.
    mask : (H, W) bool, True where a surface is.
    low, mid, high : (H, W) float32 scalar obscurance per band (after its filter, upsampled to
        full size), 1 = fully open.
    low_rgb, mid_rgb, high_rgb : (H, W, 3) float32 per-band obscurance with colour bleeding.
    obscurance : (H, W) float32 combined scalar obscurance, 1 = fully open.
    obscurance_rgb : (H, W, 3) float32 combined obscurance with colour bleeding.
    final : (H, W, 3) float32 linear RGB lit image.
    view, projection : (4, 4) float32 camera matrices (OpenGL conventions, column vectors).
    settings : JSON string of every setting used, reaches in world units.

    In a notebook a ``Maps`` displays as its panel (``panel.png``); :meth:`show` gives one map.
    """

    position: np.ndarray
    normal: np.ndarray
    albedo: np.ndarray
    mask: np.ndarray
    low: np.ndarray
    mid: np.ndarray
    high: np.ndarray
    low_rgb: np.ndarray
    mid_rgb: np.ndarray
    high_rgb: np.ndarray
    obscurance: np.ndarray
    obscurance_rgb: np.ndarray
    final: np.ndarray
    view: np.ndarray
    projection: np.ndarray
    settings: str
    timings_ms: dict[str, float] = field(default_factory=dict)

    def arrays(self) -> dict[str, np.ndarray]:
        """The arrays of ``maps.npz`` (``settings`` as a 0-d unicode array)."""
        out = {}
        for f in fields(self):
            if f.name == "timings_ms":
                continue
            v = getattr(self, f.name)
            out[f.name] = (
                np.asarray(v) if f.name in ("settings", "mask") else np.asarray(v, np.float32)
            )
        return out

    def show(self, name: str = "panel") -> Picture:
        """A picture of this frame for a notebook cell: ``"panel"`` (the Figure 3 layout, as
        ``panel.png``) or one map of :data:`SHOWN` with its colour scale, e.g. ``show("mid")``.
        The picture displays as PNG; its ``image`` is the (H, W, 3) uint8 RGB array."""
        if name == "panel":
            return Picture(figure3(self))
        if name not in SHOWN:
            raise SettingsError(
                f"no map named '{name}' to show", f"use one of panel, {', '.join(SHOWN)}"
            )
        return Picture(scaled_map(self, name))

    def _repr_png_(self) -> bytes:
        """IPython's display protocol: a ``Maps`` in a notebook cell shows its panel."""
        return png_bytes(figure3(self))


@dataclass(frozen=True, eq=False)
class Picture:
    """An (H, W, 3) uint8 RGB image that a notebook displays as PNG (``_repr_png_``)."""

    image: np.ndarray

    def _repr_png_(self) -> bytes:
        return png_bytes(self.image)


def png_bytes(img: np.ndarray) -> bytes:
    """An (H, W, 3) uint8 image encoded as PNG, in memory."""
    buf = io.BytesIO()
    Image.fromarray(img).save(buf, format="PNG")
    return buf.getvalue()


#: RGB of the background of the map PNGs and of the viewer's map modes: a colour that no grey
#: map has (the bleeding map only by chance), the comparison figures' (compare.BACKGROUND).
MAP_BACKGROUND8 = (204, 217, 237)


def factor8(x: np.ndarray) -> np.ndarray:
    """A [0, 1] factor map to uint8 without gamma."""
    return np.round(np.clip(x, 0.0, 1.0) * 255.0).astype(np.uint8)


def map8(x: np.ndarray, mask: np.ndarray) -> np.ndarray:
    """A factor map (H, W) or (H, W, 3) to (H, W, 3) uint8, :data:`MAP_BACKGROUND8` outside
    ``mask``."""
    img = factor8(x)
    if img.ndim == 2:
        img = np.repeat(img[:, :, None], 3, axis=2)
    bg = np.array(MAP_BACKGROUND8, np.uint8)
    return np.where(np.asarray(mask, bool)[:, :, None], img, bg)


def images(maps: Maps) -> dict[str, np.ndarray]:
    """The uint8 images of a frame, keyed by file stem (without the panel)."""
    return {
        "final": to_srgb8(maps.final),
        "obscurance": map8(maps.obscurance, maps.mask),
        "low": map8(maps.low, maps.mask),
        "mid": map8(maps.mid, maps.mask),
        "high": map8(maps.high, maps.mask),
        "bleeding": map8(maps.obscurance_rgb, maps.mask),
    }


#: What :meth:`Maps.show` draws one at a time: the PNG stem, its title, and the array whose
#: values the colour scale gives (None: the sRGB-encoded final image, which has no scale).
SHOWN: dict[str, tuple[str, str | None]] = {
    "low": ("low-frequency band", "low"),
    "mid": ("mid-frequency band", "mid"),
    "high": ("high-frequency band", "high"),
    "obscurance": ("combined obscurance", "obscurance"),
    "bleeding": ("obscurance with colour bleeding", "obscurance_rgb"),
    "final": ("final image (linear RGB, sRGB-encoded)", None),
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


def scaled_map(maps: Maps, name: str) -> np.ndarray:
    """The PNG image ``name`` of :func:`images` beside its colour scale (the factor from 0,
    fully occluded, to 1, fully open, as the PNG draws it), titled with its mean over the
    covered pixels (all channels for the bleeding map), as an (H, W, 3) uint8 image."""
    title, source = SHOWN[name]
    img = images(maps)[name]
    if source is not None:
        values = np.asarray(getattr(maps, source), np.float64)[np.asarray(maps.mask, bool)]
        mean = f"{values.mean():.3f}" if values.size else "-"
        title = f"{title} (mean {mean})"
        img = np.concatenate([img, _scale_bar(img.shape[0])], axis=1)
    return panel([(title, img)], columns=1)


def _scale_bar(height: int) -> np.ndarray:
    """A vertical grey ramp from 1 (white, top) to 0 (black), ticks at 0, 0.5 and 1, and the
    background colour's swatch ("none": no surface) at the bottom, as a (height, 96, 3) uint8
    image."""
    width, bar = 96, 16
    canvas = Image.new("RGB", (width, height), (255, 255, 255))
    draw = ImageDraw.Draw(canvas)
    font = _font(max(10, min(14, height // 16)))
    top, bottom = 8, max(9, height - 40)
    for y in range(top, bottom + 1):
        v = round(255 * (bottom - y) / max(bottom - top, 1))
        draw.line([(8, y), (8 + bar, y)], fill=(v, v, v))
    draw.rectangle([8, top, 8 + bar, bottom], outline=(0, 0, 0))
    for value in (1.0, 0.5, 0.0):
        y = round(bottom - value * (bottom - top))
        draw.line([(8 + bar, y), (12 + bar, y)], fill=(0, 0, 0))
        label = {1.0: "1 open", 0.0: "0 shut"}.get(value, f"{value:g}")
        draw.text((15 + bar, y - 6), label, fill=(0, 0, 0), font=font)
    swatch = min(height - 4, bottom + 12)
    draw.rectangle([8, swatch, 8 + bar, min(height - 2, swatch + 12)], fill=MAP_BACKGROUND8)
    draw.text((15 + bar, swatch), "none", fill=(0, 0, 0), font=font)
    return np.asarray(canvas)
