"""What the window shows (the view modes) and the display pass that draws it: ``view.frag``
reads a renderer texture (:meth:`~obscurances.renderer.Renderer.texture`) and maps it for the
eye as ``render``'s PNGs do (factors as they are, linear colours sRGB-encoded)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from ..camera import Camera
from ..errors import SettingsError
from ..gl import ProgramCache, uniform_buffer
from ..maps import MAP_BACKGROUND8
from ..settings import BANDS as _BANDS
from ..settings import LowSource, VoxelConstants


@dataclass(frozen=True)
class ViewMode:
    """What the window shows: a renderer texture (``source``) through ``view.frag``'s ``kind``."""

    key: str
    label: str
    kind: str  # VIEW_<kind> in view.frag
    source: str  # final | combined | low | mid | high | position | normal
    needs_reference: bool = False


VIEW_MODES: tuple[ViewMode, ...] = (
    ViewMode("final", "final image", "LINEAR_RGB", "final"),
    ViewMode("obscurance", "combined obscurance", "FACTOR_A", "combined"),
    ViewMode("bleeding", "obscurance with colour bleeding", "FACTOR_RGB", "combined"),
    ViewMode("low", "low-frequency band", "FACTOR_A", "low"),
    ViewMode("mid", "mid-frequency band", "FACTOR_A", "mid"),
    ViewMode("high", "high-frequency band", "FACTOR_A", "high"),
    ViewMode("position", "camera-space position (0.5 + p / diagonal)", "POSITION", "position"),
    ViewMode("normal", "camera-space normal (0.5 + n / 2)", "NORMAL", "normal"),
    ViewMode("albedo", "albedo", "ALBEDO", "position"),
    ViewMode("depth", "depth (near white, far black)", "DEPTH", "position"),
    ViewMode("grid", "the low band's voxel grid, seen from the camera", "GRID", "position"),
    ViewMode("sso", "compare: SSO obscurance", "FACTOR_A", "combined", True),
    ViewMode("reference", "compare: reference", "REFERENCE", "combined", True),
    ViewMode("error", "compare: SSO - reference (red: SSO brighter)", "ERROR", "combined", True),
)
_VIEW_KINDS = (
    "LINEAR_RGB",
    "FACTOR_RGB",
    "FACTOR_A",
    "POSITION",
    "NORMAL",
    "DEPTH",
    "ALBEDO",
    "REFERENCE",
    "ERROR",
    "GRID",
)
VIEW_DEFINES = {f"VIEW_{k}": i for i, k in enumerate(_VIEW_KINDS)}
# The grid mode's image units in view.frag (the counts, then the colours).
GRID_UNIT = 0
# The grid of a frame without one (the screen's low band): one empty cell, so that view.frag's
# block and images are declared the same in every mode.
_NO_GRID = VoxelConstants(np.eye(3, 4, dtype=np.float32), np.zeros(4), np.ones(4), 1.0)


def _view_program(programs: ProgramCache, grid: VoxelConstants | None):
    """``view.frag`` for a frame's ``grid`` (its march bound: every cell of the grid once)."""
    block = grid or _NO_GRID
    defines = {
        **VIEW_DEFINES,
        "SSO_VOXEL_UNIT": GRID_UNIT,
        "SSO_VOXEL_STEPS": int(sum(block.shape)) + 2 if grid is not None else 1,
    }
    return programs.get("fullscreen.vert", "view.frag", defines, {"voxel_constants": block.glsl()})


def view_mode(key: str) -> ViewMode:
    for m in VIEW_MODES:
        if m.key == key:
            return m
    raise SettingsError(
        f"unknown view mode '{key}'", f"use one of {', '.join(m.key for m in VIEW_MODES)}"
    )


def check_mode(mode: ViewMode, has_reference: bool) -> ViewMode:
    if mode.needs_reference and not has_reference:
        raise SettingsError(
            f"view mode '{mode.key}' compares with a reference",
            "give --reference FILE.npz (a maps.npz or reference.npz)",
        )
    return mode


def source_texture(renderer: Any, source: str) -> Any:
    """The texture a mode shows. A band is the full-size one the combination writes (its filter
    applied, upsampled as ``render``'s low.png ... high.png are), not the band's own map at 1/4
    or 1/2 size (that one, drawn with texelFetch, filled a corner of the window)."""
    if source in _BANDS:
        return renderer.combiner.bands[_BANDS.index(source)]
    return renderer.texture(source)


class ViewPass:
    """``view.frag`` over the window: its program, the reference obscurance as a texture (a
    1x1 white one without a reference), and the draw of one mode."""

    def __init__(self, ctx: Any, reference: np.ndarray | None = None):
        self.ctx = ctx
        self.programs = ProgramCache(ctx)
        self._vao = None
        self._program = None
        self.reference = None
        if reference is not None:  # (H, W) obscurance, top row first
            ref = np.ascontiguousarray(np.flipud(reference), np.float32)
            tex = ctx.texture((ref.shape[1], ref.shape[0]), 1, ref.tobytes(), dtype="f4")
            tex.repeat_x = tex.repeat_y = False
            self.reference = tex
        self._dummy = ctx.texture((1, 1), 1, np.ones(1, np.float32).tobytes(), dtype="f4")
        self._ubo = None  # the grid mode's VoxelConstants

    def draw(
        self, renderer: Any, mode: ViewMode, camera: Camera, diagonal: float, gain: float
    ) -> None:
        """Draw ``mode`` of ``renderer``'s last frame into the bound framebuffer."""
        import moderngl

        grid = None
        if renderer.low_source == LowSource.VOXELS and renderer.voxelizer.counts is not None:
            grid = renderer.voxel_constants
        if mode.kind == "GRID" and grid is None:  # a frame without a grid: its low band
            mode = view_mode("low")
        program = _view_program(self.programs, grid if mode.kind == "GRID" else None)
        self._bind_grid(renderer, program, grid if mode.kind == "GRID" else None)
        if program is not self._program:
            if self._vao is not None:
                self._vao.release()
            self._vao = self.ctx.vertex_array(program, [])
            self._program = program
        if mode.needs_reference and self.reference is None:
            mode = view_mode("obscurance")
        source_texture(renderer, mode.source).use(0)
        renderer.texture("position").use(1)
        (self.reference or self._dummy).use(2)
        for name, value in (
            ("u_source", 0),
            ("u_position", 1),
            ("u_reference", 2),
            ("u_mode", VIEW_DEFINES[f"VIEW_{mode.kind}"]),
            ("u_gain", gain),
            ("u_background", tuple(c / 255.0 for c in MAP_BACKGROUND8)),
        ):
            if name in program:
                program[name].value = value
        if "u_inv_projection" in program:
            inverse = np.linalg.inv(np.asarray(renderer.projection, np.float64))
            program["u_inv_projection"].write(np.ascontiguousarray(inverse.T, np.float32))
        if "u_range" in program:
            program["u_range"].value = (
                (diagonal, 0.0) if mode.kind == "POSITION" else (camera.near, camera.far)
            )
        self.ctx.disable(moderngl.DEPTH_TEST | moderngl.BLEND | moderngl.CULL_FACE)
        self._vao.render(moderngl.TRIANGLES, vertices=3)

    def _bind_grid(self, renderer: Any, program: Any, grid: VoxelConstants | None) -> None:
        """The VoxelConstants block (binding 0) and, for the grid mode, the grid's images."""
        self._ubo = uniform_buffer(self.ctx, self._ubo, (grid or _NO_GRID).pack(), 0)
        if "VoxelConstants" in program:
            program["VoxelConstants"].binding = 0
        if grid is not None:
            renderer.voxelizer.counts.bind_to_image(GRID_UNIT, read=True, write=False)
            renderer.voxelizer.colours.bind_to_image(GRID_UNIT + 1, read=True, write=False)

    def reloaded(self) -> ProgramCache:
        """``view.frag`` compiled afresh (F5) into a new cache; raises on a shader error."""
        fresh = ProgramCache(self.ctx)
        try:
            _view_program(fresh, None)
        except Exception:
            fresh.clear()
            raise
        return fresh

    def use_programs(self, programs: ProgramCache) -> None:
        """Draw with ``programs`` (from :meth:`reloaded`) from now on."""
        self.programs.clear()
        self.programs = programs
        self._program = None

    def release(self) -> None:
        self.programs.clear()
        for obj in (self._vao, self.reference, self._dummy, self._ubo):
            if obj is not None:
                obj.release()
        self._vao = self.reference = self._dummy = self._ubo = None
