"""Reading a dataset folder back: samples as dicts of NumPy arrays.

:func:`read` yields every sample the index lists as written (``ok`` or ``skipped``), in index
order, from ``.npz`` files or WebDataset shards alike (a sample still staged for a shard is not
read). :class:`SampleFolder` is the same as a sequence (``len`` and indexing), which is what a
PyTorch ``DataLoader`` takes as a map-style dataset; torch itself is not needed here
(docs/dataset.md has the example).
"""

from __future__ import annotations

import os
from collections.abc import Iterator, Sequence
from pathlib import Path

from ..errors import ObscuranceError
from .layouts import LAYOUTS
from .store import INDEX, read_index


class SampleFolder:
    """The written samples of ``folder``; ``names`` picks arrays (default: every array a sample
    holds); ``meta`` adds the index row under ``"meta"`` (a dict, not an array)."""

    def __init__(
        self, folder: str | os.PathLike, names: Sequence[str] | None = None, meta: bool = False
    ):
        self.folder = Path(folder)
        if not (self.folder / INDEX).exists():
            raise ObscuranceError(
                f"'{self.folder}' has no {INDEX}", "pass a folder written by 'obscurances dataset'"
            )
        latest = {r["key"]: r for r in read_index(self.folder)}
        self.rows = [
            r
            for r in latest.values()
            if r.get("status") in ("ok", "skipped") and _layout(r).in_place(self.folder, r)
        ]
        self.names = None if names is None else list(names)
        self.meta = meta

    def __len__(self) -> int:
        return len(self.rows)

    def __getitem__(self, i: int) -> dict:
        row = self.rows[i]
        out: dict = _layout(row).load(self.folder, row, self.names)
        if self.meta:
            out["meta"] = row
        return out

    def __iter__(self) -> Iterator[dict]:
        for i in range(len(self)):
            yield self[i]


def read(
    folder: str | os.PathLike, names: Sequence[str] | None = None, meta: bool = False
) -> Iterator[dict]:
    """Yield the samples of a dataset folder as dicts of float32 arrays (see SampleFolder)."""
    yield from SampleFolder(folder, names, meta)


def _layout(row: dict):
    """The layout of a row (rows written before the WebDataset layout have no ``format``)."""
    return LAYOUTS[row.get("format", "npz")]
