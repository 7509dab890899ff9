"""Every float map of a frame in one multi-layer OpenEXR file (``maps.exr``), and back.

Compositing tools (Blender, Nuke, Natron) read OpenEXR; ``maps.npz`` is for NumPy. The file is
one scanline part, ZIP-compressed, pixels top row first as EXR stores them (``INCREASING_Y``),
channels named ``layer.channel`` as the multi-layer convention has it:

=================  ===========================  ======  ========================================
layer              channels                     type    why that type
=================  ===========================  ======  ========================================
position           X Y Z                        float   camera-space coordinates: half's 11-bit
                                                        mantissa would move a point 1/2048 of its
                                                        distance, more than a pixel's footprint
normal             X Y Z                        half    unit vectors: half is 0.03° or better
albedo             R G B                        half    linear colour in [0, 1]
low, mid, high     Y                            half    factors in [0, 1] (1 = open)
low_rgb, mid_rgb,  R G B                        half    the bands with colour bleeding
high_rgb
obscurance         Y                            half    combined scalar factor
obscurance_rgb     R G B                        half    combined with colour bleeding
final              R G B                        half    the lit image, linear RGB
(default layer)    R G B A                      half    the lit image again, alpha = coverage, so
                                                        a viewer that shows no layers shows it
=================  ===========================  ======  ========================================

Header attributes: ``worldToCamera`` and ``worldToNDC`` (the standard ones, Imath's row-vector
convention, so the transposes of the OpenGL matrices), ``obscurances:view`` and
``obscurances:projection`` (as in ``maps.npz``: OpenGL, column vectors) and
``obscurances:settings`` (the settings JSON). The mask is ``A > 0``.

Checked outside Python: OpenEXR's own ``exrheader`` (3.1.5, Debian's ``openexr``) lists every
channel with its type, and OpenImageIO's ``oiiotool`` (2.4.7, Debian's ``openimageio-tools``)
reads the pixels: ``oiiotool maps.exr --ch obscurance.Y --printstats`` gives the minimum and
mean of ``maps.npz``'s obscurance to half precision (tests/test_exr.py runs both where they are
installed). Not checked here: Blender, Nuke, Natron.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from .errors import ObscuranceError
from .maps import Maps

#: Layer -> (channel names, dtype). Order: the table in the module docstring.
LAYERS: dict[str, tuple[tuple[str, ...], type]] = {
    "position": (("X", "Y", "Z"), np.float32),
    "normal": (("X", "Y", "Z"), np.float16),
    "albedo": (("R", "G", "B"), np.float16),
    "low": (("Y",), np.float16),
    "mid": (("Y",), np.float16),
    "high": (("Y",), np.float16),
    "low_rgb": (("R", "G", "B"), np.float16),
    "mid_rgb": (("R", "G", "B"), np.float16),
    "high_rgb": (("R", "G", "B"), np.float16),
    "obscurance": (("Y",), np.float16),
    "obscurance_rgb": (("R", "G", "B"), np.float16),
    "final": (("R", "G", "B"), np.float16),
}


def _openexr():
    try:
        import OpenEXR
    except ImportError:
        raise ObscuranceError(
            "writing and reading EXR files needs the OpenEXR bindings, which are not installed",
            "install them with: pip install openexr",
        ) from None
    return OpenEXR


def exr_channels(maps: Maps) -> dict[str, np.ndarray]:
    """The (H, W) arrays of ``maps.exr`` by channel name, each in the dtype it is stored in."""
    out: dict[str, np.ndarray] = {}
    for layer, (names, dtype) in LAYERS.items():
        a = np.asarray(getattr(maps, layer))
        a = a[:, :, None] if a.ndim == 2 else a
        for k, c in enumerate(names):
            out[f"{layer}.{c}"] = np.ascontiguousarray(a[:, :, k], dtype)
    for c in "RGB":
        out[c] = out[f"final.{c}"].copy()
    out["A"] = np.asarray(maps.mask, np.float16)
    return out


def write_exr(maps: Maps, path: str | os.PathLike) -> Path:
    """Write ``maps`` to the multi-layer EXR file ``path`` (see the module docstring)."""
    exr = _openexr()
    view = np.asarray(maps.view, np.float32)
    proj = np.asarray(maps.projection, np.float32)
    header = {
        "compression": exr.ZIP_COMPRESSION,
        "type": exr.scanlineimage,
        "worldToCamera": np.ascontiguousarray(view.T),
        "worldToNDC": np.ascontiguousarray((proj @ view).T),
        "obscurances:view": view,
        "obscurances:projection": proj,
        "obscurances:settings": str(maps.settings),
    }
    path = Path(path)
    exr.File(header, exr_channels(maps)).write(str(path))
    return path


def read_exr(path: str | os.PathLike) -> Maps:
    """A :class:`Maps` from a file :func:`write_exr` wrote (float32 arrays, half values
    widened; ``timings_ms`` empty)."""
    exr = _openexr()
    path = Path(path)
    if not path.is_file():
        raise ObscuranceError(f"'{path}' is not a file", "give the path of a maps.exr")
    try:
        f = exr.File(str(path), separate_channels=True)
    except Exception as exc:  # the bindings raise RuntimeError / OSError with the reason
        raise ObscuranceError(
            f"cannot read '{path}' as OpenEXR ({exc})", "give a maps.exr that write_exr wrote"
        ) from None
    channels = {k: v.pixels for k, v in f.channels().items()}
    header = f.header()
    fields: dict[str, object] = {}
    for layer, (names, _) in LAYERS.items():
        try:
            planes = [np.asarray(channels[f"{layer}.{c}"], np.float32) for c in names]
        except KeyError as exc:
            raise ObscuranceError(
                f"'{path}' has no channel {exc.args[0]}", "give a maps.exr that write_exr wrote"
            ) from None
        fields[layer] = planes[0] if len(planes) == 1 else np.stack(planes, axis=-1)
    return Maps(
        mask=np.asarray(channels["A"]) > 0,
        view=np.asarray(header["obscurances:view"], np.float32),
        projection=np.asarray(header["obscurances:projection"], np.float32),
        settings=str(header.get("obscurances:settings", "{}")),
        **fields,
    )
