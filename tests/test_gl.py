"""The context module: the freed heap kept mapped on llvmpipe, the software-rasteriser test."""

from __future__ import annotations

import os
import platform
import subprocess
import sys

import pytest

from obscurances import gl

# Allocate 96 MiB in 64 KiB blocks (heap, not mmap: below glibc's 128 KiB mmap threshold), touch
# it, free it all, and print how much of it stayed resident.
_PROBE = """
import ctypes, re, sys
from obscurances import gl
if sys.argv[1] == "keep":
    assert gl.keep_freed_heap()
libc = ctypes.CDLL(None)
libc.malloc.restype = ctypes.c_void_p
libc.free.argtypes = (ctypes.c_void_p,)
def rss():
    return int(re.search(r"VmRSS:\\s+(\\d+)", open("/proc/self/status").read()).group(1)) // 1024
before = rss()
blocks = [libc.malloc(64 * 1024) for _ in range(96 * 16)]
for b in blocks:
    ctypes.memset(b, 1, 64 * 1024)
for b in reversed(blocks):
    libc.free(b)
print(rss() - before)
"""


def _resident_after_free(mode: str) -> int:
    env = {**os.environ, gl.KEEP_HEAP_ENV: "1"}
    out = subprocess.run(
        [sys.executable, "-c", _PROBE, mode], env=env, capture_output=True, text=True, check=True
    )
    return int(out.stdout.strip())


@pytest.mark.skipif(
    platform.system() != "Linux" or platform.libc_ver()[0] != "glibc", reason="needs glibc"
)
def test_keep_freed_heap_keeps_freed_memory_resident():
    assert _resident_after_free("default") < 16  # glibc trims the heap's free top
    assert _resident_after_free("keep") > 80  # kept: the next frame does not fault it in again


def test_keep_freed_heap_can_be_turned_off(monkeypatch):
    monkeypatch.setenv(gl.KEEP_HEAP_ENV, "0")
    assert gl.keep_freed_heap() is False


class _Info:
    def __init__(self, renderer: str):
        self.info = {"GL_RENDERER": renderer}


def test_is_software_names_the_cpu_rasterisers():
    for name in ("llvmpipe (LLVM 15.0.6, 256 bits)", "softpipe", "Google SwiftShader"):
        assert gl.is_software(_Info(name)), name
    for name in ("NVIDIA H100 80GB HBM3/PCIe/SSE2", "AMD Radeon RX 7900", ""):
        assert not gl.is_software(_Info(name)), name


def test_the_bench_timer_follows_the_rasteriser():
    from obscurances.timing import resolve_timer

    assert resolve_timer(_Info("llvmpipe"), "auto") == "wall"
    assert resolve_timer(_Info("NVIDIA H100"), "auto") == "gpu"
    assert resolve_timer(_Info("llvmpipe"), "gpu") == "gpu"
