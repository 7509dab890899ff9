"""One dataset worker: a GL renderer and the current model's scene and Embree BVH, reused.

:class:`SampleWorker` is a plain class; the Ray driver makes one Ray actor of it per worker and
the one-process fallback makes one in the driver's process. A worker is given a model
(:meth:`load`), then that model's samples one by one (:meth:`sample`): the model is read once and
its BVH built once per animation frame, for every view, size and settings variant. A
sample's bytes depend only on its job (the renderer starts every frame afresh: no temporal
history crosses samples), so any worker gives the same file.
"""

from __future__ import annotations

import io
import os
import socket
import time

import numpy as np

from ..errors import ObscuranceError
from .keys import code_version, file_digest
from .manifest import GROUPS
from .views import camera_for, camera_record


class SampleWorker:
    """Renders and traces samples; ``threads``: tracing threads (the bytes do not depend on
    it). ``own_process``: the worker is a process of its own (a Ray actor), whose llvmpipe may
    rasterise on ``threads`` threads only (Mesa reads LP_NUM_THREADS when the GL context is
    made), as Ray gives each worker its CPUs."""

    def __init__(self, threads: int = 1, own_process: bool = False):
        self.threads = int(threads)
        if own_process:
            os.environ["LP_NUM_THREADS"] = str(self.threads)
        self.label = f"{socket.gethostname()}:{os.getpid()}"
        self._renderer = None
        self._model_id: tuple[str, bool] | None = None
        self._scene = None
        self._animation = None
        self._tracer_key: tuple | None = None
        self._tracer = None

    def code_version(self) -> str:
        return code_version()

    def load(self, model: dict) -> str | None:
        """Make ``model`` (a built-in name or a file, maybe animated) current; the reason on
        failure (one line), None on success. The same model again costs nothing."""
        ident = (model["id"], bool(model.get("animated")))  # a file can be both, still and moving
        if ident == self._model_id:
            return None
        self._model_id = self._scene = self._animation = self._tracer = None
        self._tracer_key = None
        try:
            from ..loaders import load_model, load_scene

            if model.get("builtin"):
                scene = load_scene(model["builtin"])
            else:
                scene = load_model(model["path"])
                # On a cluster the file is read on the worker's node: it must be the one whose
                # content is in the sample keys.
                if model["id"] != f"sha256:{file_digest(model['path'])}":
                    return (
                        f"model file '{model['path']}' on {socket.gethostname()} is not the "
                        "driver's (its content differs); copy the same file to every node"
                    )
            if model.get("animated"):
                from ..animation import Animation

                self._animation = Animation(scene)
            self._scene = scene
        except ObscuranceError as exc:
            return str(exc)
        except Exception as exc:  # a model that breaks a library: its samples fail, not the run
            return f"{type(exc).__name__}: {exc}"
        self._model_id = ident
        return None

    def sample(self, job: dict) -> tuple[dict, bytes | None]:
        """(row fields, the sample file's bytes) for one sample of the current model; on an error
        the fields say ``failed`` with the reason and the bytes are None."""
        start = time.perf_counter()
        try:
            fields, arrays = self._make(job)
        except Exception as exc:
            known = isinstance(exc, ObscuranceError)
            reason = str(exc) if known else f"{type(exc).__name__}: {exc}"
            return {"status": "failed", "reason": reason, "worker": self.label}, None
        buf = io.BytesIO()
        np.savez_compressed(buf, **arrays)  # zip entries dated 1980-01-01: same bytes every time
        fields["timings"]["total_s"] = round(time.perf_counter() - start, 4)
        return {**fields, "status": "ok", "reason": None, "worker": self.label}, buf.getvalue()

    def close(self) -> None:
        """Release the GL renderer and the context it made."""
        if self._renderer is not None:
            self._renderer.release()
            self._renderer.ctx.release()
            self._renderer = None

    # ------------------------------------------------------------------------------------------
    def _make(self, job: dict) -> tuple[dict, dict[str, np.ndarray]]:
        from ..renderer import Renderer
        from ..settings import SSOSettings

        if self._model_id is None or job["model_id"] != self._model_id[0]:
            raise RuntimeError("the worker's model is not the job's (load it first)")
        timings: dict[str, float] = {}
        t = None
        if self._animation is not None:
            frame = job["frame"]
            period = self._animation.period
            t = frame["t"] if "t" in frame else frame["index"] * period / frame["of"]
            scene, bounds = self._animation.scene_at(t), self._animation.bounds
        else:
            scene, bounds = self._scene, self._scene.bounds
        size = tuple(job["size"])
        camera = camera_for(job["view"], bounds, size)
        settings = SSOSettings.from_dict(job["settings"]).validate()
        clock = time.perf_counter()
        if self._renderer is None:
            self._renderer = Renderer()
        renderer = self._renderer
        renderer.check_size(size)
        renderer.set_scene(scene)
        renderer.reset_history()  # a still frame of its own, whatever came before
        renderer.render(camera, settings, size)
        maps = renderer.read_maps(settings)
        timings["render_s"] = round(time.perf_counter() - clock, 4)
        holds = set(job["holds"])
        arrays = {n: v for n, v in maps.arrays().items() if n in holds}
        rays, trace_s = 0, 0.0
        for prefix, heightfield in (("ref_", False), ("hf_", True)):
            if not holds & {f"{prefix}{n}" for n in GROUPS["sso"]}:
                continue
            ref = self._trace(scene, maps, settings, job, t, heightfield)
            arrays.update(
                {f"{prefix}{n}": v for n, v in ref.maps.arrays().items() if f"{prefix}{n}" in holds}
            )
            rays += ref.rays
            trace_s += ref.seconds
            timings["heightfield_s" if heightfield else "trace_s"] = round(ref.seconds, 4)
        ordered = {n: np.asarray(arrays[n], np.float32) for n in job["holds"]}
        fields = {
            "t": t,
            "camera": camera_record(camera),
            "triangles": int(scene.triangle_count),
            "rays": int(rays),
            "trace_seconds": round(trace_s, 4),
            "timings": timings,
        }
        return fields, ordered

    def _trace(self, scene, maps, settings, job, t, heightfield: bool):
        from ..trace import SceneTracer, trace_reference

        tracer = None
        if not heightfield:
            if self._tracer_key != (self._model_id, t):  # one BVH per model and frame
                self._tracer = SceneTracer(scene)
                self._tracer_key = (self._model_id, t)
            tracer = self._tracer
        return trace_reference(
            scene,
            maps,
            settings,
            spp=job["spp"],
            seed=job["ray_seed"],
            heightfield=heightfield,
            threads=self.threads,
            scene_tracer=tracer,
        )
