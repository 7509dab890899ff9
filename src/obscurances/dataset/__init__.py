"""Datasets at scale: G-buffers, SSO maps and ray-traced references over many models and views.

* :func:`run_dataset` — make every sample of a manifest not yet in a folder, on Ray or in one
  process (``obscurances dataset MANIFEST.toml --out DIR`` on the command line).
* :func:`read` / :class:`SampleFolder` — the samples back as dicts of NumPy arrays.
* :func:`load_manifest` — read and validate a manifest.

docs/dataset.md describes the manifest, the sample layout and running on a Ray cluster.

The modules, in the order a run uses them: :mod:`.manifest` (the TOML manifest), :mod:`.views`
(its cameras), :mod:`.keys` (a sample's key), :mod:`.plan` (the samples in chunks),
:mod:`.driving` (the pool of chunks and its workers), :mod:`.worker` (one worker),
:mod:`.layouts` and :mod:`.store` (the folder), :mod:`.run` (the run; :mod:`.reaper` stops the
Ray processes it started, however it ends), :mod:`.reader` (reading it back); :mod:`.learned`,
an estimator trained on such samples (a post-process on read-back maps).
"""

from __future__ import annotations

from .manifest import ARRAY_NAMES, GROUPS, Manifest, ManifestError, load_manifest
from .reader import SampleFolder, read
from .run import Summary, run_dataset

__all__ = [
    "ARRAY_NAMES",
    "GROUPS",
    "Manifest",
    "ManifestError",
    "SampleFolder",
    "Summary",
    "load_manifest",
    "read",
    "run_dataset",
]
