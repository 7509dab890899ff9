"""What the cost model's memory cases read (``benchmarks/cost_model.py --memory-case``): the
process's resident memory from ``/proc/self/status`` and the GPU-side bytes of a renderer's GL
objects, computed from their sizes and formats (on llvmpipe those live in the same process
memory). Moved out of cost_model.py to keep it under 500 lines.
"""

from __future__ import annotations

import resource
from pathlib import Path

BYTES = {"f1": 1, "u1": 1, "i1": 1, "f2": 2, "u2": 2, "i2": 2, "f4": 4, "u4": 4, "i4": 4}
DEPTH_BYTES = 4  # a 24-bit depth renderbuffer, stored in 32 bits


def _proc_status() -> dict[str, int]:
    out = {}
    for line in Path("/proc/self/status").read_text().splitlines():
        k, _, v = line.partition(":")
        if k in ("VmHWM", "VmRSS"):
            out[k + "_kib"] = int(v.split()[0])
    out["ru_maxrss_kib"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    return out


def _gl_objects(obj, seen: set, depth: int = 0):
    """Every moderngl Texture, Renderbuffer and Buffer reachable from an obscurances object."""
    import moderngl

    if id(obj) in seen or depth > 6:
        return
    seen.add(id(obj))
    if isinstance(obj, (moderngl.Texture, moderngl.Renderbuffer, moderngl.Buffer)):
        yield obj
    elif isinstance(obj, dict):
        for v in obj.values():
            yield from _gl_objects(v, seen, depth + 1)
    elif isinstance(obj, (list, tuple)):
        for v in obj:
            yield from _gl_objects(v, seen, depth + 1)
    elif type(obj).__module__.startswith("obscurances") and hasattr(obj, "__dict__"):
        for k, v in vars(obj).items():
            if k not in ("ctx", "programs", "scene", "_scene"):
                yield from _gl_objects(v, seen, depth + 1)


def _gl_bytes(o) -> int:
    import moderngl

    if isinstance(o, moderngl.Buffer):
        return int(o.size)
    if isinstance(o, moderngl.Renderbuffer):
        per = DEPTH_BYTES if o.depth else o.components * BYTES.get(o.dtype, 4)
        return o.width * o.height * per * max(1, o.samples)
    n = o.width * o.height * o.components * BYTES.get(o.dtype, 4)
    mip = o.filter[0] in (
        moderngl.LINEAR_MIPMAP_LINEAR,
        moderngl.NEAREST_MIPMAP_NEAREST,
        moderngl.LINEAR_MIPMAP_NEAREST,
        moderngl.NEAREST_MIPMAP_LINEAR,
    )
    return n * 4 // 3 if mip else n


def gpu_bytes(renderer) -> dict[str, int]:
    """Bytes of every texture, renderbuffer and buffer the renderer holds, by the renderer
    attribute that owns it, computed from sizes and formats (mipmapped textures x 4/3, depth
    renderbuffers at 4 bytes per texel). The G-buffer pass's scene data (vertex/index buffers and
    material textures, under ``_parts``) is counted apart from its render targets."""
    import moderngl

    seen: set = set()
    out: dict[str, int] = {}
    gb = renderer.gbuffer
    scene_objs = list(_gl_objects(getattr(gb, "_parts", []), seen))
    out["scene_textures"] = sum(_gl_bytes(o) for o in scene_objs if isinstance(o, moderngl.Texture))
    out["scene_buffers"] = sum(_gl_bytes(o) for o in scene_objs if isinstance(o, moderngl.Buffer))
    for name, value in vars(renderer).items():
        if name in ("ctx", "programs", "scene"):
            continue
        objs = list(_gl_objects(value, seen))
        if objs:
            out[name] = sum(_gl_bytes(o) for o in objs)
    out["total"] = sum(out.values())
    return out
