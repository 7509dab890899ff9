"""What trimesh reads silently wrong, or misreports, from a model's bytes: checked before it
parses them (:func:`obscurances.loaders.load_model`)."""

from __future__ import annotations

import re
from pathlib import Path

from .errors import ModelError, display


def check_model_bytes(data: bytes, p: Path, ext: str) -> None:
    """Raise :class:`ModelError` for an OBJ face with index 0 or a binary STL cut short."""
    if ext == ".obj":
        _check_obj_indices(data, p)
    if ext == ".stl":
        _check_stl_count(data, p)


_OBJ_ZERO_INDEX = re.compile(rb"(?m)^[ \t]*f[ \t][^\n]*?(?<=[ \t/])[+]?0+(?=[/ \t\r\n]|$)")


def _check_obj_indices(data: bytes, p: Path) -> None:
    """OBJ counts vertices from 1; trimesh reads an index 0 as the last vertex, silently."""
    m = _OBJ_ZERO_INDEX.search(data)
    if m:
        line = data.count(b"\n", 0, m.start()) + 1
        raise ModelError(
            f"model file '{display(p)}' line {line}: a face refers to vertex 0",
            "OBJ counts vertices from 1 (or from -1 backwards); fix the exporter or the file",
        )


def _check_stl_count(data: bytes, p: Path) -> None:
    """A binary STL (not starting with 'solid', the ASCII form's keyword) is an 80-byte header,
    a little-endian uint32 triangle count and 50 bytes a triangle; trimesh reads a file that
    declares more than it holds as no triangles at all."""
    if data[:5].lower() == b"solid" or len(data) < 84:
        return
    declared = int.from_bytes(data[80:84], "little")
    holds = (len(data) - 84) // 50
    if declared > holds:
        raise ModelError(
            f"model file '{display(p)}' declares {declared:,} triangles but holds "
            f"{holds:,} ({len(data):,} bytes; a binary STL takes 84 + 50 a triangle)",
            "the file is cut short: copy or export it again",
        )
