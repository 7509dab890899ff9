"""Values a user types as text: an image size ``WxH`` and a vector ``X,Y,Z``.

The one parser of each, below every front end: the command line (``cli/args.py``), dataset
manifests (``dataset/manifest.py``) and the benchmark scripts call these, and each words a
:class:`ValueTextError` for its own vocabulary (a flag, a manifest key). A
:class:`ValueTextError` is a :class:`ValueError` too, so ``argparse`` takes these as ``type=``.
"""

from __future__ import annotations

from .errors import ObscuranceError

__all__ = ["ValueTextError", "parse_size", "parse_vec3"]


class ValueTextError(ObscuranceError, ValueError):
    """Text that is not the value asked for; the message says what it should look like."""


def parse_size(text: str) -> tuple[int, int]:
    """``"800x600"`` (or ``"800X600"``) as ``(width, height)`` in whole pixels, both >= 1.

    Raises :class:`ValueTextError` for anything else (``"800"``, ``"8.5x6"``, ``"0x600"``).
    """
    try:
        w, h = (int(p) for p in str(text).lower().split("x"))
    except ValueError:
        raise ValueTextError(f"'{text}' is not WxH, e.g. 800x600") from None
    if w < 1 or h < 1:
        raise ValueTextError(f"size {w}x{h} must be at least 1x1")
    return w, h


def parse_vec3(text: str) -> tuple[float, float, float]:
    """``"-800,420,60"`` as three floats (x, y, z); what they may be (finite, non-zero) is the
    reader's to check.

    Raises :class:`ValueTextError` unless the text is three comma-separated numbers.
    """
    try:
        parts = tuple(float(p) for p in str(text).split(","))
    except ValueError:
        parts = ()
    if len(parts) != 3:
        raise ValueTextError(f"'{text}' is not X,Y,Z (three comma-separated numbers)")
    return parts  # type: ignore[return-value]
