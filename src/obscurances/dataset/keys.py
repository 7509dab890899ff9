"""Sample keys: a SHA-256 of everything a sample's bytes depend on.

A sample file is ``<key>.npz``. Its key hashes, as canonical JSON (sorted keys, no spaces): the
model's identity (a built-in scene's name, or the SHA-256 of the model file's bytes), the
animation frame, the view spec, the image size, the settings (every field), the manifest seed,
the rays per pixel, the arrays kept and the code version. The same inputs give the same name on
any machine, so a rerun writes only what is missing; a change of any input is a new sample.
The tracer's seed is the key's first 32 bits, so every sample has its own ray noise.
"""

from __future__ import annotations

import functools
import hashlib
import json
from pathlib import Path

from .. import __version__

_SOURCE_SUFFIXES = (".py", ".vert", ".frag", ".geom", ".glsl")
#: Shell modules that draw or trace nothing a sample holds: left out of the code version, so that
#: a change to the command line or the viewer keeps a dataset's keys.
_SHELL = {"cli", "cli.py", "viewer", "viewer.py", "video.py", "compare.py", "__main__.py"}


@functools.lru_cache(maxsize=1)
def code_version() -> str:
    """``<package version>+<first 12 hex of a SHA-256 over the package's sources>``: any change
    to the code or shaders that draw or trace a sample gives new keys (the shell is left out)."""
    root = Path(__file__).resolve().parent.parent
    digest = hashlib.sha256()
    for path in sorted(root.rglob("*")):
        rel = path.relative_to(root).parts
        if path.suffix in _SOURCE_SUFFIXES and "__pycache__" not in rel and rel[0] not in _SHELL:
            digest.update(path.relative_to(root).as_posix().encode())
            digest.update(b"\0")
            digest.update(path.read_bytes())
    return f"{__version__}+{digest.hexdigest()[:12]}"


def file_digest(path: str | Path) -> str:
    """SHA-256 of a file's bytes (read in 1 MiB blocks)."""
    digest = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def canonical(data: object) -> str:
    return json.dumps(data, sort_keys=True, separators=(",", ":"))


def sample_key(inputs: dict) -> str:
    """32 hex digits (128 bits) of the SHA-256 of the canonical JSON of ``inputs``."""
    return hashlib.sha256(canonical(inputs).encode()).hexdigest()[:32]


def ray_seed(key: str) -> int:
    return int(key[:8], 16)
