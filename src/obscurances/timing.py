"""The one timing core: how ``obscurances bench`` and the benchmark scripts time frames.

Standard library only at import (the peer benchmark's workers load this file by path in a
virtual environment without the package's dependencies). A frame is timed on the wall clock as
an application draws it: the GPU is idle before it starts (``finish`` before) and the time runs
until the frame is done (``finish`` inside the drawn callable, or after it).
"""

from __future__ import annotations

import contextlib
import statistics
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

from .errors import SettingsError

if TYPE_CHECKING:
    import moderngl

TIMERS = ("auto", "wall", "gpu")


def check_frames(frames: int | None, most: int | None = None, flag: str = "--frames") -> None:
    """A frame count a user gave: at least 1 (and at most ``most``); ``None`` means the command's
    own default. Raises :class:`~obscurances.errors.SettingsError` naming ``flag``."""
    if frames is None or (frames >= 1 and (most is None or frames <= most)):
        return
    if most is None:
        raise SettingsError(f"{flag} {frames} must be at least 1", "give a positive count")
    raise SettingsError(f"{flag} {frames} is outside 1..{most}", "give a positive frame count")


def warm_up(draw: Callable[[], Any], seconds: float) -> int:
    """Call ``draw`` at least once and until ``seconds`` have passed; returns the calls made."""
    start, n = time.perf_counter(), 0
    while n == 0 or time.perf_counter() - start < seconds:
        draw()
        n += 1
    return n


def wall_ms(draw: Callable[[], Any]) -> float:
    """Milliseconds of wall clock that one call of ``draw`` takes."""
    start = time.perf_counter()
    draw()
    return (time.perf_counter() - start) * 1e3


def query_ms(ctx: moderngl.Context, draw: Callable[[], Any], query: Any = None) -> float:
    """Milliseconds of GPU time of the commands ``draw`` submits, from a GL timer query
    (``GL_TIME_ELAPSED``; ``query`` reused when given): what a GPU driver should be measured by
    (on llvmpipe the query does not time the rasterisation, which happens at the flush)."""
    query = query or ctx.query(time=True)
    with query:
        draw()
    return query.elapsed / 1e6


def frame_times(draw: Callable[[], Any], frames: int) -> list[float]:
    """:func:`wall_ms` of ``frames`` calls of ``draw``, in order."""
    return [wall_ms(draw) for _ in range(frames)]


def summary(ms: Sequence[float]) -> dict[str, float]:
    """Median, minimum and maximum of frame times (ms), rounded to the microsecond."""
    return {
        "median": round(statistics.median(ms), 3),
        "min": round(min(ms), 3),
        "max": round(max(ms), 3),
    }


def medians(laps: dict[str, Sequence[float]]) -> dict[str, float]:
    """Per pass, the median of its laps (ms), rounded to the microsecond."""
    return {k: round(statistics.median(v), 3) for k, v in laps.items()}


def resolve_timer(ctx: Any, timer: str) -> str:
    """``timer`` with "auto" made concrete: "wall" on a software rasteriser (GL timer queries do
    not time llvmpipe's draws, which rasterise at the flush), "gpu" elsewhere."""
    if timer != "auto":
        return timer
    from .gl import is_software

    return "wall" if is_software(ctx) else "gpu"


@dataclass
class FrameTimes:
    """What :func:`bench_frames` measured: per-pass laps, their sums, and whole frames (wall
    clock, and GPU time when the timer is "gpu"), all in ms."""

    timer: str
    laps: dict[str, list[float]] = field(default_factory=dict)
    sums: list[float] = field(default_factory=list)
    frames: list[float] = field(default_factory=list)
    gpu_frames: list[float] = field(default_factory=list)


def bench_frames(
    renderer: Any,
    camera: Any,
    settings: Any,
    size: tuple[int, int],
    frames: int,
    warmup_s: float = 1.0,
    timer: str = "auto",
    progress: Callable[[], Any] | None = None,
) -> FrameTimes:
    """Time ``frames`` frames of ``renderer``'s scene after ``warmup_s`` seconds of untimed ones
    (``progress``, when given, is called after each timed pair, outside the timed draws).

    Two kinds of frame, alternated: one drawn as an application draws it (every pass submitted,
    one ``ctx.finish()`` at the end, where a viewer swaps), which gives the frame time, and one
    with a finish after every pass (``Renderer.render(timing=True)``), which gives each pass's
    share (the finishes keep the driver from overlapping one pass with the next, so those laps
    sum to more). With the GPU timer the frame also gets one timer query around it.
    """
    ctx = renderer.ctx
    out = FrameTimes(resolve_timer(ctx, timer))

    def passes() -> None:
        renderer.render(camera, settings, size, timing=True, keep_bands=False, timer=out.timer)

    warm_up(passes, warmup_s)
    query = ctx.query(time=True) if out.timer == "gpu" else None

    def frame() -> None:
        with query or contextlib.nullcontext():
            renderer.render(camera, settings, size, timing=False, keep_bands=False)
        ctx.finish()

    for _ in range(frames):
        passes()
        for k, v in renderer.timings_ms.items():
            out.laps.setdefault(k, []).append(v)
        out.sums.append(sum(renderer.timings_ms.values()))
        ctx.finish()
        out.frames.append(wall_ms(frame))
        if query is not None:
            out.gpu_frames.append(query.elapsed / 1e6)
        if progress is not None:
            progress()
    return out


def interleaved_laps(
    renderer: Any,
    camera: Any,
    configs: Sequence[Any],
    size: tuple[int, int],
    rounds: int,
    frames: int,
) -> list[list[dict[str, float]]]:
    """Per-pass laps (ms) of several settings on one scene, timed in turn so that a slow spell
    of a shared machine falls on all of them: per round, each of ``configs`` gets one untimed
    frame after the switch and then ``frames`` timed ones (``Renderer.render(timing=True)``, a
    finish after every pass). Returns, per configuration, each timed frame's laps in order."""
    out: list[list[dict[str, float]]] = [[] for _ in configs]
    for _ in range(rounds):
        for settings, laps in zip(configs, out, strict=True):
            renderer.render(camera, settings, size, timing=True, keep_bands=False)
            for _ in range(frames):
                renderer.render(camera, settings, size, timing=True, keep_bands=False)
                laps.append(dict(renderer.timings_ms))
    return out


# Per-pass laps of a frame (Renderer.render(timing=True)): the same core for every pass.
# "cpu": the process's CPU time (every thread, llvmpipe's rasteriser threads included), closed
# by a finish like "wall": on a machine whose cores other work shares, the time this process
# spent, which a slow spell of the others' lengthens far less than the wall clock.
PASS_TIMERS = ("wall", "gpu", "cpu")  # how PassClock measures ("auto" is the CLI's choice)


def cpu_ms(draw: Callable[[], Any]) -> float:
    """Milliseconds of this process's CPU time (all its threads) that one call of ``draw``
    takes: with a ``finish`` inside it, the CPU work of a frame on a software rasteriser."""
    start = time.process_time()
    draw()
    return (time.process_time() - start) * 1e3


class PassClock:
    """Milliseconds per pass; free when timing is off. ``timer`` "wall": wall clock, each pass
    closed by ``ctx.finish()`` (llvmpipe rasterises at the flush, so its GL timer queries do not
    measure the draws); "gpu": GL timer queries (``GL_TIME_ELAPSED``) around each pass, no
    finish between them, the GPU's own time, what a GPU driver should be measured by; "cpu":
    as "wall" but in the process's CPU time (a shared machine's A/B runs)."""

    def __init__(
        self,
        ctx: moderngl.Context,
        enabled: bool,
        timer: str = "wall",
        pool: list[moderngl.Query] | None = None,
    ):
        if timer not in PASS_TIMERS:
            raise SettingsError(
                f"timer '{timer}' is not one of {', '.join(PASS_TIMERS)}",
                "use 'wall' on a software rasteriser, 'gpu' on a GPU",
            )
        self.ctx, self.enabled, self.laps = ctx, enabled, {}
        self.gpu = enabled and timer == "gpu"
        self._now = time.process_time if timer == "cpu" else time.perf_counter
        # moderngl cannot delete a query object: the renderer keeps one pool and reuses it.
        self._pool = pool if pool is not None else []
        self._done: list[tuple[str, moderngl.Query]] = []
        self._open: moderngl.Query | None = None
        if self.gpu:
            self._begin()
        elif enabled:
            ctx.finish()
        self.t = self._now()

    def _begin(self) -> None:
        n = len(self._done)
        if n == len(self._pool):
            self._pool.append(self.ctx.query(time=True))
        self._open = self._pool[n]
        self._open.__enter__()  # glBeginQuery; ended by the next lap

    def lap(self, name: str) -> None:
        if not self.enabled:
            return
        if self.gpu:
            self._open.__exit__(None, None, None)
            self._done.append((name, self._open))
            self._begin()
            return
        self.ctx.finish()
        now = self._now()
        self.laps[name] = (now - self.t) * 1e3
        self.t = now

    def close(self) -> dict[str, float]:
        """The laps (waiting for the GPU's query results)."""
        if self.gpu and self._open is not None:
            self._open.__exit__(None, None, None)  # the query begun after the last lap
            self._open = None
            for name, query in self._done:
                self.laps[name] = query.elapsed / 1e6
            self._done = []
        return self.laps
