"""The one place that creates OpenGL contexts, and the shader loader.

Contexts: :func:`create_context` makes a headless OpenGL 4.5 core context through EGL (Mesa
llvmpipe on a machine without a GPU, the GPU driver elsewhere). The viewer wraps the context of its
own window with ``window=True``. Nothing else in the package calls ``moderngl.create_context``.
On llvmpipe it also keeps freed heap memory mapped between frames (:func:`keep_freed_heap`).

Shaders are package data files (``obscurances/shaders``). :func:`shader_source` does three things
only, leaving the rest to GLSL's own preprocessor: it prepends ``#version 450 core``, injects
``#define`` s, and resolves ``#include "name"`` from the package folder or from generated
includes (the uniform-block declarations, :meth:`~obscurances.settings.UniformBlock.glsl`).
"""

from __future__ import annotations

import ctypes
import os
import re
from importlib import resources

import moderngl

from .errors import GLUnavailableError

GLSL_VERSION = "#version 450 core"
_INCLUDE = re.compile(r'^\s*#include\s+"([^"]+)"\s*$', re.M)

# Overridable for live reload (the viewer's F5): a folder read instead of the package data.
SHADER_DIR_ENV = "OBSCURANCES_SHADER_DIR"


def create_context(window: bool = False) -> moderngl.Context:
    """An OpenGL 4.5 core context: headless EGL, or the current window's when ``window``.

    Raises :class:`~obscurances.errors.GLUnavailableError` (with the fix) when none can be made.
    """
    try:
        if window:
            ctx = moderngl.create_context(require=450)
        else:
            ctx = moderngl.create_context(standalone=True, backend="egl", require=450)
    except Exception as exc:  # glcontext raises bare Exceptions with the EGL error text
        reason = " ".join(str(exc).split()) or type(exc).__name__
        raise GLUnavailableError(
            f"no OpenGL 4.5 context could be created through {'the window' if window else 'EGL'} "
            f"({reason})",
            "install Mesa's EGL and DRI drivers (apt-get install libegl1 libgl1-mesa-dri) or a "
            "GPU driver with EGL",
        ) from None
    if is_software(ctx):
        keep_freed_heap()
    return ctx


#: GL_RENDERER words of the software rasterisers (Mesa's llvmpipe and softpipe, SwiftShader).
SOFTWARE_RASTERISERS = ("llvmpipe", "softpipe", "swiftshader")


def is_software(ctx: moderngl.Context) -> bool:
    """Whether ``ctx`` rasterises on the CPU: its GL targets live in host memory, its frames
    allocate on the CPU heap, and GL timer queries do not time its draws."""
    name = str(ctx.info.get("GL_RENDERER", "")).lower()
    return any(word in name for word in SOFTWARE_RASTERISERS)


# Software rasterisers allocate a frame's working memory on the CPU heap and free it when the
# frame is drawn (llvmpipe's per-scene bins: tens of megabytes for a big model). glibc gives the
# top of its heap back to the kernel once more than 128 KiB lies free there (M_TRIM_THRESHOLD), so
# every frame faulted those pages in again; the measurement is in docs/performance.md ("Measurements
# behind choices in the code").
KEEP_FREED_HEAP_BYTES = 1 << 30
M_TRIM_THRESHOLD = -1  # glibc's malloc.h
KEEP_HEAP_ENV = "OBSCURANCES_KEEP_FREED_HEAP"  # "0": leave the process's allocator alone


def keep_freed_heap() -> bool:
    """Ask glibc to keep up to :data:`KEEP_FREED_HEAP_BYTES` of freed heap mapped instead of
    returning it to the kernel after every frame. Called by :func:`create_context` for llvmpipe.

    A process-wide setting: set ``OBSCURANCES_KEEP_FREED_HEAP=0`` to leave the allocator as it
    is. Returns whether it was set (False off glibc, where nothing is changed).
    """
    if os.environ.get(KEEP_HEAP_ENV, "1") == "0":
        return False
    try:
        libc = ctypes.CDLL(None)
        mallopt = libc.mallopt
    except (OSError, AttributeError):  # not glibc (musl, macOS): nothing to set
        return False
    mallopt.argtypes, mallopt.restype = (ctypes.c_int, ctypes.c_int), ctypes.c_int
    return bool(mallopt(M_TRIM_THRESHOLD, KEEP_FREED_HEAP_BYTES))


def make_current(ctx: moderngl.Context) -> None:
    """Make ``ctx`` the thread's current context and leave it so.

    Not ``with ctx:``: leaving that block restores whatever was current before, which for a
    fresh standalone context is no context at all, and GL calls then silently do nothing.
    """
    ctx.mglo.__enter__()


def uniform_buffer(
    ctx: moderngl.Context, buffer: moderngl.Buffer | None, data: bytes, binding: int
) -> moderngl.Buffer:
    """``data`` written into ``buffer`` (a new one where there is none or its size differs: the
    old one is released) and bound to uniform block ``binding``; returns the buffer in use. The
    one way a pass or the viewer keeps a std140 block between frames."""
    if buffer is None or buffer.size != len(data):
        if buffer is not None:
            buffer.release()
        buffer = ctx.buffer(reserve=len(data))
    buffer.write(data)
    buffer.bind_to_uniform_block(binding)
    return buffer


def read_shader(name: str) -> str:
    folder = os.environ.get(SHADER_DIR_ENV)
    if folder:
        with open(os.path.join(folder, name), encoding="utf-8") as f:
            return f.read()
    return (
        resources.files("obscurances")
        .joinpath("shaders")
        .joinpath(name)
        .read_text(encoding="utf-8")
    )


def shader_source(
    name: str, defines: dict[str, object] | None = None, includes: dict[str, str] | None = None
) -> str:
    """The full GLSL text of package shader ``name`` with ``defines`` and includes applied."""
    includes = includes or {}

    def expand(text: str, depth: int) -> str:
        if depth > 8:
            raise RuntimeError(f"shader includes nested deeper than 8 in {name} (a cycle?)")

        def one(m: re.Match[str]) -> str:
            inc = m.group(1)
            body = includes[inc] if inc in includes else read_shader(inc)
            return f"// begin {inc}\n{expand(body, depth + 1)}// end {inc}\n"

        return _INCLUDE.sub(one, text)

    header = [GLSL_VERSION]
    header += [
        f"#define {k} {int(v) if isinstance(v, bool) else v}" for k, v in (defines or {}).items()
    ]
    return "\n".join(header) + f"\n#line 1\n{expand(read_shader(name), 0)}"


class ProgramCache:
    """Compiled programs keyed by (shader names, defines, includes); cleared on reload."""

    def __init__(self, ctx: moderngl.Context):
        self.ctx = ctx
        self._programs: dict[tuple, moderngl.Program] = {}

    def get(
        self,
        vertex: str,
        fragment: str,
        defines: dict[str, object] | None = None,
        includes: dict[str, str] | None = None,
    ) -> moderngl.Program:
        key = (
            vertex,
            fragment,
            tuple(sorted((defines or {}).items())),
            tuple(sorted((includes or {}).items())),
        )
        prog = self._programs.get(key)
        if prog is None:
            prog = self.ctx.program(
                vertex_shader=shader_source(vertex, defines, includes),
                fragment_shader=shader_source(fragment, defines, includes),
            )
            self._programs[key] = prog
        return prog

    def clear(self) -> None:
        for prog in self._programs.values():
            prog.release()
        self._programs.clear()
