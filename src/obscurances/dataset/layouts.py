"""How a dataset folder holds its samples: one ``.npz`` a sample, or WebDataset tar shards.

A layout is one entry of :data:`LAYOUTS`; the run and the reader look a sample's up by the
``format`` of its index row, never by an if-chain on names.

* ``npz`` (the default): ``DIR/<key>.npz``, written atomically as each sample arrives.
* ``webdataset``: ``DIR/shard-<16 hex>.tar``, each shard the ``shard_samples`` consecutive
  samples of the manifest (manifest order), each sample's arrays as ``<key>.<array>.npy``
  members and its planned index row as ``<key>.json`` (the WebDataset convention: the sample's
  key is the member name up to its first dot), so the ``webdataset`` package and
  ``ray.data.read_webdataset`` read it without obscurances. A shard's members are fixed by the
  plan, so its bytes do not depend on which worker made which sample or when: until every one of
  its samples is made, the finished ones wait in ``DIR/.staging/<key>.npz`` (atomic files, which
  a killed run keeps and the rerun does not make again); then the shard is written to a
  temporary name and renamed, whole or not at all, and its staged files removed. The shard's
  name is a hash of its samples' keys, so two manifests' shards never collide.
"""

from __future__ import annotations

import hashlib
import io
import json
import tarfile
from pathlib import Path

import numpy as np

from ..errors import ObscuranceError
from .plan import Planned
from .store import STAGING, atomic_file, sample_path, write_atomic


class NpzFolder:
    """One ``<key>.npz`` a sample (``np.savez_compressed``), written as it arrives."""

    name = "npz"

    def __init__(self, folder: Path, plan: list[Planned], shard_samples: int):
        self.folder, self.plan = folder, plan
        self.shards_written = 0

    def row_fields(self, planned: Planned) -> dict:
        return {"format": self.name, "file": f"{planned.key}.npz"}

    def made(self, key: str) -> bool:
        return sample_path(self.folder, key).exists()

    def put(self, planned: Planned, data: bytes) -> None:
        write_atomic(sample_path(self.folder, planned.key), data)

    def finish(self) -> list[str]:
        """Write what can be written at the end of a run; the files held back (none here)."""
        return []

    @staticmethod
    def in_place(folder: Path, row: dict) -> bool:
        return (folder / row["file"]).exists()

    @staticmethod
    def load(folder: Path, row: dict, names: list[str] | None) -> dict[str, np.ndarray]:
        with np.load(folder / row["file"]) as z:
            _check(row["key"], z.files, names)
            return {n: z[n] for n in (names or z.files)}


class WebDataset:
    """Tar shards of ``shard_samples`` consecutive samples (see the module's docstring)."""

    name = "webdataset"

    def __init__(self, folder: Path, plan: list[Planned], shard_samples: int):
        self.folder, self.plan, self.staging = folder, plan, folder / STAGING
        self.shards: dict[str, list[Planned]] = {}
        self.shard_of: dict[str, str] = {}
        for i in range(0, len(plan), shard_samples):
            members = plan[i : i + shard_samples]
            digest = hashlib.sha256("\n".join(p.key for p in members).encode()).hexdigest()
            name = f"shard-{digest[:16]}.tar"
            self.shards[name] = members
            self.shard_of.update({p.key: name for p in members})
        self.staging.mkdir(exist_ok=True)
        self.shards_written = 0
        for name, members in self.shards.items():  # a kill after a shard's rename
            if (folder / name).exists():
                for p in members:
                    self._staged(p.key).unlink(missing_ok=True)

    def _staged(self, key: str) -> Path:
        return self.staging / f"{key}.npz"

    def row_fields(self, planned: Planned) -> dict:
        return {"format": self.name, "file": self.shard_of[planned.key]}

    def made(self, key: str) -> bool:
        return (self.folder / self.shard_of[key]).exists() or self._staged(key).exists()

    def put(self, planned: Planned, data: bytes) -> None:
        write_atomic(self._staged(planned.key), data)
        name = self.shard_of[planned.key]
        if all(self._staged(p.key).exists() for p in self.shards[name]):
            self._write(name)

    def finish(self) -> list[str]:
        held = []
        for name, members in self.shards.items():
            if (self.folder / name).exists():
                continue
            if all(self._staged(p.key).exists() for p in members):
                self._write(name)  # made by a run killed before it could write the shard
            else:
                held.append(name)
        if not held and not any(self.staging.iterdir()):
            self.staging.rmdir()  # nothing waits: the folder holds shards and the index only
        return held

    def _write(self, name: str) -> None:
        members = self.shards[name]
        with atomic_file(self.folder / name) as f, tarfile.open(fileobj=f, mode="w") as tar:
            for p in members:
                meta = json.dumps(p.row, sort_keys=True).encode()
                _add(tar, f"{p.key}.json", meta)
                with np.load(self._staged(p.key)) as z:
                    for array in z.files:
                        buf = io.BytesIO()
                        np.save(buf, z[array], allow_pickle=False)
                        _add(tar, f"{p.key}.{array}.npy", buf.getvalue())
        self.shards_written += 1
        for p in members:
            self._staged(p.key).unlink(missing_ok=True)

    @staticmethod
    def in_place(folder: Path, row: dict) -> bool:
        return (folder / row["file"]).exists()

    @staticmethod
    def load(folder: Path, row: dict, names: list[str] | None) -> dict[str, np.ndarray]:
        prefix = f"{row['key']}."
        with tarfile.open(folder / row["file"]) as tar:
            members = {
                m.name[len(prefix) : -len(".npy")]: m
                for m in tar.getmembers()
                if m.name.startswith(prefix) and m.name.endswith(".npy")
            }
            _check(row["key"], list(members), names)
            return {
                n: np.load(io.BytesIO(tar.extractfile(members[n]).read()), allow_pickle=False)  # type: ignore[union-attr]
                for n in (names or members)
            }


def _add(tar: tarfile.TarFile, name: str, data: bytes) -> None:
    """One member with fixed metadata (date 0, owner 0, mode 0644): equal data give equal shard
    bytes on any machine."""
    info = tarfile.TarInfo(name)
    info.size, info.mtime, info.mode = len(data), 0, 0o644
    info.uid = info.gid = 0
    info.uname = info.gname = ""
    tar.addfile(info, io.BytesIO(data))


def _check(key: str, held: list[str], names: list[str] | None) -> None:
    missing = [n for n in names or () if n not in held]
    if missing:
        raise ObscuranceError(
            f"sample {key} has no array {', '.join(missing)}",
            f"ask for some of {', '.join(held)} (the manifest's holds)",
        )


#: The layouts by the name ``--format`` and the index rows' ``format`` give.
LAYOUTS: dict[str, type[NpzFolder] | type[WebDataset]] = {
    NpzFolder.name: NpzFolder,
    WebDataset.name: WebDataset,
}
