"""A manifest's samples, each with its key, its job for a worker and its index row, in chunks.

Samples are ordered model by model, then animation frame, view, size and settings variant; a
chunk is up to ``manifest.chunk`` consecutive samples of one model and frame, so the worker that
takes it reads the model and builds its BVH once for all of them.
"""

from __future__ import annotations

from dataclasses import dataclass

from .keys import code_version, file_digest, ray_seed, sample_key
from .manifest import Manifest, ModelSpec


@dataclass(frozen=True)
class Planned:
    """One sample: ``model`` is the worker's model job, ``job`` its sample job, ``row`` the
    index fields known before it runs."""

    key: str
    model: dict
    job: dict
    row: dict
    group: tuple[int, int]  # (model number, frame number): the unit that shares a BVH


def model_job(spec: ModelSpec) -> dict:
    """The worker's model job; the id is what the key knows of the model."""
    if spec.builtin is not None:
        ident = f"builtin:{spec.builtin}"
    else:
        try:
            ident = f"sha256:{file_digest(spec.path)}"
        except OSError:  # missing or unreadable: the worker's load says why, its samples fail
            ident = f"path:{spec.path}"
    return {
        "id": ident,
        "name": spec.name,
        "builtin": spec.builtin,
        "path": spec.path,
        "animated": spec.frames is not None,
    }


def plan_samples(manifest: Manifest) -> list[Planned]:
    version = code_version()
    holds = list(manifest.holds)
    planned, seen = [], set()
    for m_i, spec in enumerate(manifest.models):
        model = model_job(spec)
        for f_i, frame in enumerate(spec.frames if spec.frames is not None else [None]):
            for view in manifest.views:
                for size in manifest.sizes:
                    for name, settings in manifest.settings.items():
                        inputs = {
                            "model": model["id"],
                            "frame": frame,
                            "view": view,
                            "size": list(size),
                            "settings": settings.to_dict(),
                            "seed": manifest.seed,
                            "spp": manifest.spp,
                            "holds": holds,
                            "code": version,
                        }
                        key = sample_key(inputs)
                        job = {
                            **inputs,
                            "key": key,
                            "model_id": model["id"],
                            "ray_seed": ray_seed(key),
                        }
                        row = {
                            "key": key,
                            "file": f"{key}.npz",
                            "model": spec.name,
                            "source": spec.source,
                            "model_id": model["id"],
                            "frame": frame,
                            "view": view,
                            "size": list(size),
                            "settings_name": name,
                            "settings": settings.to_dict(),
                            "seeds": {
                                "manifest": manifest.seed,
                                "rays": ray_seed(key),
                                "pattern": settings.seed,
                            },
                            "spp": manifest.spp,
                            "holds": holds,
                            "code_version": version,
                        }
                        if key not in seen:  # identical variants are one sample
                            seen.add(key)
                            planned.append(Planned(key, model, job, row, (m_i, f_i)))
    return planned


def chunks(samples: list[Planned], size: int) -> list[list[Planned]]:
    """Consecutive samples of one (model, frame), at most ``size`` each."""
    out: list[list[Planned]] = []
    for p in samples:
        if out and out[-1][0].group == p.group and len(out[-1]) < size:
            out[-1].append(p)
        else:
            out.append([p])
    return out
