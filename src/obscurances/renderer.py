"""The SSO renderer: numbered phases over one G-buffer.

1. G-buffer   - the scene drawn once into position, flat normal and albedo (MRT), and with
                ``--temporal`` the motion vectors from the previous frame.
   Downsample - the G-buffer at each smaller size a band asks for (``--BAND-resolution``).
2. Obscurance - one pass per frequency band (low, mid, high), each at its own size.
   Temporal   - with ``--temporal``, each band blended with its reprojected history.
   Filter     - each band smoothed depth- and normal-aware at its size (``--BAND-filter-radius``).
3. Combine    - the bands, upsampled depth- and normal-aware, into one obscurance map,
4. Composite  - and in the same pass albedo × (ambient × obscurance with bleeding + direct light).

:class:`Renderer` keeps the GL objects between frames (the viewer and the bench redraw every
frame), and with temporal accumulation the history: frames rendered one after another with the
same settings, size and scene (or an animation's successor of it, see
:meth:`GBufferPass.set_scene <obscurances.passes.GBufferPass.set_scene>`) accumulate; any
change starts afresh. :class:`Maps` is what one frame reads back, in the layout of
``maps.npz``.
"""

from __future__ import annotations

import functools

import moderngl
import numpy as np

from .camera import Camera, focal_px
from .errors import SettingsError
from .gl import ProgramCache, create_context, make_current
from .maps import Maps
from .passes import (
    BandPass,
    CombinePass,
    DownsamplePass,
    FilterPass,
    GBufferPass,
    TemporalPass,
    VoxelizePass,
    VoxelObscurancePass,
    estimator_entry,
    read_gbuffer,
    read_texture,
)
from .scene import Scene
from .settings import (
    BANDS,
    BandConstants,
    Estimator,
    FilterConstants,
    LowSource,
    SSOSettings,
    TemporalConstants,
    band_constants,
    combine_constants,
    composite_constants,
    filter_constants,
    low_source,
    near_constants,
    temporal_constants,
    voxel_constants,
)
from .timing import PassClock, check_frames

PASS_NAMES: tuple[str, ...] = (
    "gbuffer",
    "downsample",
    "low_near",  # the low band's near field from the screen, with --voxel-near above 0
    "voxelize",  # the grid's update: parts that moved (nothing for a still scene)
    "low",
    "mid",
    "high",
    "low_temporal",
    "mid_temporal",
    "high_temporal",
    "low_filter",
    "mid_filter",
    "high_filter",
    "combine",  # with the composite (phase 4), drawn by the same pass
)


def _current(method):
    """Run a Renderer method with its context current: a process may hold several contexts
    (two renderers, a window and a headless one), and GL calls go to the current one."""

    @functools.wraps(method)
    def wrapper(self, *args, **kwargs):
        make_current(self.ctx)
        return method(self, *args, **kwargs)

    return wrapper


class Renderer:
    """GL state for rendering SSO frames: passes, programs and the current scene's buffers.

    Parameters
    ----------
    ctx : a moderngl context; by default a headless EGL one from
        :func:`obscurances.gl.create_context`.
    """

    def __init__(self, ctx: moderngl.Context | None = None):
        self.ctx = ctx or create_context()
        self.programs = ProgramCache(self.ctx)
        self.gbuffer = GBufferPass(self.ctx, self.programs)
        # Per estimator's pass class (passes.registry), one pass per band, made when first
        # drawn; ``bands`` holds the ones the last frame used.
        self._band_passes: dict[type[BandPass], dict[str, BandPass]] = {}
        self.bands = dict(self._passes_of(SSOSettings().estimator))
        self.temporals = {b: TemporalPass(self.ctx, self.programs) for b in BANDS}
        self.filters = {b: FilterPass(self.ctx, self.programs) for b in BANDS}
        self.levels: dict[int, DownsamplePass] = {}
        self._bands_kept = False
        self.combiner = CombinePass(self.ctx, self.programs)
        # --low-source voxels: the scene's voxel grid, kept between frames and updated where
        # parts moved, and the low band traced through it beyond its near field, which the
        # screen estimator draws (docs/algorithm.md, section 3.3); voxel_constants: the last
        # frame's grid; low_source: the source that drew the last frame's low band.
        self.voxelizer = VoxelizePass(self.ctx, self.programs)
        self.voxel_band = VoxelObscurancePass(self.ctx, self.programs)
        self.voxel_constants = None
        self.low_near: moderngl.Texture | None = None  # the last voxel low band's near field
        self.low_source = LowSource.SCREEN
        self.scene: Scene | None = None
        self.timings_ms: dict[str, float] = {}
        self._queries: list[moderngl.Query] = []  # GL timer queries, reused (timer "gpu")
        self.constants: dict[str, BandConstants] = {}
        self.filter_constants: dict[str, FilterConstants] = {}
        self.temporal_constants: dict[str, TemporalConstants] = {}
        # Temporal accumulation: the frame index since the history began (0: no history; the
        # sample pattern advances with it), what the history was made with (any change of it
        # starts afresh), and the previous frame's camera (for the motion vectors).
        self.frame = 0
        self._history_key: tuple | None = None
        self._previous: tuple[np.ndarray, np.ndarray] | None = None
        # Per band, the texture the combination read: the filter's output, or the band's own
        # where its filter is off (``bands[b].output`` stays the unfiltered band).
        self.band_maps: dict[str, moderngl.Texture] = {}

    @property
    def max_size(self) -> int:
        return int(
            min(
                self.ctx.info["GL_MAX_TEXTURE_SIZE"],
                self.ctx.info["GL_MAX_RENDERBUFFER_SIZE"],
                *self.ctx.info["GL_MAX_VIEWPORT_DIMS"],
            )
        )

    def check_size(self, size: tuple[int, int]) -> tuple[int, int]:
        w, h = (int(s) for s in size)
        limit = self.max_size
        if w < 1 or h < 1 or w > limit or h > limit:
            raise SettingsError(
                f"image size {w}x{h} is outside 1x1 .. {limit}x{limit} (this GL's limit)",
                f"give --size WxH with both sides between 1 and {limit}",
            )
        return w, h

    def set_scene(self, scene: Scene) -> None:
        self.scene = scene

    # ------------------------------------------------------------------------------------------
    @_current
    def render(
        self,
        camera: Camera,
        settings: SSOSettings,
        size: tuple[int, int],
        timing: bool = False,
        keep_bands: bool = True,
        timer: str = "wall",
    ) -> moderngl.Texture:
        """Render one frame of the current scene; returns the composite texture.

        ``keep_bands`` writes the bands at full size too, as :meth:`read_maps` needs; a frame
        that is only displayed or timed can skip that. With ``timing``, :attr:`timings_ms`
        holds milliseconds per pass: ``timer`` "wall", wall clock with ``ctx.finish()``
        closing every pass (GL timer queries are unreliable for draws on llvmpipe, which
        rasterises at the flush); "gpu", GL timer queries, for a GPU driver.
        """
        if self.scene is None:
            raise RuntimeError("Renderer.render needs a scene: call set_scene first")
        size = self.check_size(size)
        settings.validate()
        clock = PassClock(self.ctx, timing, timer, self._queries)

        # Phase 1: G-buffer (with motion vectors from the previous frame's camera and part
        # positions when accumulating over time a scene whose parts move: an animation's next
        # frame and those after it). A still scene's motion is the camera's alone, which the
        # temporal pass makes from the two cameras' matrices: no motion target, and no second
        # transform per vertex (docs/algorithm.md, "A still scene needs no motion target";
        # measured: docs/performance.md, "Measurements behind choices in the code").
        temporal = settings.temporal
        gb = self.gbuffer
        gb.resize(size)
        moving = temporal and (
            gb.is_successor(self.scene) or (self.scene is gb.scene and gb.with_motion)
        )
        gb.set_scene(self.scene, settings.smooth_normals, motion=moving)
        self.view = camera.view()
        self.projection = camera.projection(size[0] / size[1])
        diagonal, mean_albedo = self.scene.diagonal, self.scene.mean_albedo
        key = (settings, size, self.gbuffer.generation, diagonal, tuple(mean_albedo))
        restart = not temporal or key != self._history_key or self._previous is None
        self.frame = 0 if restart else self.frame + 1
        self._history_key = key if temporal else None
        previous = (self.view, self.projection) if restart else self._previous
        self.gbuffer.render(
            self.view, self.projection, *previous, cull_back_faces=settings.cull_back_faces
        )
        self._previous = (self.view, self.projection)
        clock.lap("gbuffer")

        self.low_source = low_source(settings, geometry=True)
        self._image_passes(
            settings,
            diagonal,
            focal_px(self.projection, size[1]),
            mean_albedo,
            clock,
            keep_bands,
            temporal=(previous[0], previous[1], restart, moving) if temporal else None,
        )
        self.timings_ms = clock.close()
        return self.combiner.final

    def reset_history(self) -> None:
        """Start temporal accumulation afresh at the next frame (as any change of settings,
        size or scene does)."""
        self._history_key = None

    def accumulate(
        self,
        camera: Camera,
        settings: SSOSettings,
        size: tuple[int, int],
        frames: int,
        timing: bool = False,
        keep_bands: bool = True,
    ) -> moderngl.Texture:
        """Render ``frames`` frames of the same view one after another (``render --frames N``):
        with ``settings.temporal`` they accumulate, a still view converging to ``frames`` times
        the samples (up to ``temporal_frames``). ``timing`` and ``keep_bands`` apply to the last
        frame, whose composite texture is returned."""
        check_frames(frames)
        for i in range(frames):
            last = i == frames - 1
            out = self.render(camera, settings, size, timing and last, keep_bands and last)
        return out

    @_current
    def render_gbuffer_arrays(
        self,
        position: np.ndarray,
        normal: np.ndarray,
        albedo: np.ndarray,
        mask: np.ndarray,
        projection: np.ndarray,
        settings: SSOSettings,
        diagonal: float,
        timing: bool = False,
    ) -> moderngl.Texture:
        """Phases 2–4 on a user-supplied G-buffer (see :func:`obscurances.compute_obscurances`)."""
        settings.validate()
        self.low_source = low_source(settings, geometry=False)
        if self.low_source == LowSource.VOXELS:
            raise SettingsError(
                "--low-source voxels needs the scene: a G-buffer alone has no voxel grid",
                "use --low-source screen with your own G-buffer",
            )
        h, w = mask.shape
        self.check_size((w, h))
        clock = PassClock(self.ctx, timing)
        self.gbuffer.upload(position, normal, albedo, mask)
        self.view = np.eye(4)
        self.projection = np.asarray(projection, np.float64)
        clock.lap("gbuffer")
        mean_albedo = np.asarray(albedo, np.float64)[mask].mean(axis=0)
        # No motion vectors for a user's G-buffer: each call is a frame of its own.
        self.frame, self._history_key, self._previous = 0, None, None
        self._image_passes(settings, diagonal, focal_px(self.projection, h), mean_albedo, clock)
        self.timings_ms = clock.close()
        return self.combiner.final

    def _image_passes(
        self,
        settings: SSOSettings,
        diagonal: float,
        focal: float,
        mean_albedo: np.ndarray,
        clock: PassClock,
        keep_bands: bool = True,
        temporal: tuple[np.ndarray, np.ndarray, bool, bool] | None = None,
    ) -> None:
        """Phases 1b to 4 on the G-buffer. ``temporal``: (previous view, previous projection,
        restart, moving: the G-buffer has motion vectors) when accumulating over time, None for
        a frame of its own."""
        # Phase 1b: the G-buffer at each smaller size an enabled band asks for.
        sources = self._levels(settings, temporal is not None and temporal[3])
        clock.lap("downsample")
        # Phase 2: obscurances, one pass per band at its source's size.
        outputs = self._bands(settings, sources, diagonal, focal, mean_albedo, clock)
        # Phase 2b: with temporal accumulation, each enabled band blended with its history,
        # before the filter: the history holds the raw band, whose per-frame range the
        # neighbourhood clamp needs, and the filter then fits its lines to the converged signal.
        self.temporal_constants = {}
        if temporal is not None:
            self._accumulate_bands(settings, sources, outputs, focal, temporal, clock)
        # Phase 2c: each enabled band filtered at its own size, where its radius is not 0.
        self._filter_bands(settings, sources, outputs, focal, clock)
        self.band_maps = dict(outputs)
        # Phases 3 and 4: combination, with the upsampling of the bands below full size, and
        # the composite, in one pass.
        self.combiner.render(
            self.gbuffer,
            outputs,
            sources,
            combine_constants(settings, focal),
            composite_constants(settings),
            keep_bands,
        )
        self._bands_kept = keep_bands
        clock.lap("combine")

    def _source_scale(self, source: GBufferPass | DownsamplePass) -> int:
        return 1 if source is self.gbuffer else source.scale

    def _levels(self, settings: SSOSettings, motion: bool) -> dict:
        """Phase 1b: per band, the G-buffer or the downsampled level it is computed on."""
        sources: dict[str, GBufferPass | DownsamplePass] = {}
        for b in BANDS:
            k = settings.band(b).resolution if settings.band(b).enabled else 1
            if k == 1:
                sources[b] = self.gbuffer
                continue
            if k not in self.levels:
                self.levels[k] = DownsamplePass(self.ctx, self.programs, k)
            if self.levels[k] not in sources.values():  # once per frame per size
                self.levels[k].render(self.gbuffer, motion)
            sources[b] = self.levels[k]
        return sources

    def _bands(self, settings, sources, diagonal, focal, mean_albedo, clock) -> dict:
        """Phase 2: each band's texture. A disabled band is a full-size texture of ones, so
        that the combination reads three inputs regardless."""
        outputs = {}
        self.constants = {}
        self.bands = dict(self._passes_of(settings.estimator))
        for b in BANDS:
            src = sources[b]
            k = self._source_scale(src)
            c = band_constants(
                settings, b, diagonal, focal / k, src.size[1], mean_albedo, self.frame
            )
            self.constants[b] = c
            if b == "low" and settings.low.enabled:
                outputs[b] = LOW_SOURCES[self.low_source](self, settings, src, c, clock)
            elif settings.band(b).enabled:
                outputs[b] = self.bands[b].render(src, c)
            else:
                self.bands[b].clear(self.gbuffer.size)
                outputs[b] = self.bands[b].output
            clock.lap(b)
        return outputs

    def _passes_of(self, estimator: Estimator) -> dict[str, BandPass]:
        """Per band, the pass of ``estimator``'s class in the registry (made on first use;
        estimators of one class, paper and hemisphere, share them)."""
        cls = estimator_entry(estimator).pass_class
        if cls not in self._band_passes:
            self._band_passes[cls] = {b: cls(self.ctx, self.programs) for b in BANDS}
        return self._band_passes[cls]

    def _accumulate_bands(self, settings, sources, outputs, focal, temporal, clock) -> None:
        """Phase 2b: each enabled band blended with its reprojected history (in ``outputs``)."""
        previous_view, previous_projection, restart, moving = temporal
        # Current camera space to the previous one, for the history's normals.
        rotation = previous_view[:3, :3] @ self.view[:3, :3].T
        # Still scene: current camera space to the previous clip space, for the motion.
        camera = {}
        if not moving:
            back = previous_projection @ previous_view @ np.linalg.inv(self.view)
            camera = {"reproject": back, "projection": self.projection}
        for b in BANDS:
            if settings.band(b).enabled:
                src = sources[b]
                tc = temporal_constants(
                    settings,
                    self.gbuffer.size,
                    self._source_scale(src),
                    focal,
                    previous_projection,
                    rotation,
                    **camera,
                )
                self.temporal_constants[b] = tc
                outputs[b] = self.temporals[b].render(src, outputs[b], tc, restart)
                clock.lap(f"{b}_temporal")

    def _filter_bands(self, settings, sources, outputs, focal, clock) -> None:
        """Phase 2c: each enabled band filtered at its own size (in ``outputs``)."""
        self.filter_constants = {}
        for b in BANDS:
            src = sources[b]
            fc = filter_constants(settings, b, focal / self._source_scale(src))
            self.filter_constants[b] = fc
            if settings.band(b).enabled and fc.radius > 0:
                outputs[b] = self.filters[b].render(src, outputs[b], fc)
                clock.lap(f"{b}_filter")  # only passes that ran are timed

    def _screen_low(self, settings, source, constants, clock) -> moderngl.Texture:
        """The low band from the depth buffer, as the other bands."""
        return self.bands["low"].render(source, constants)

    def _voxel_low(self, settings, source, constants, clock) -> moderngl.Texture:
        """The low band from the scene: the near field (``voxel_near`` × d_max) from the
        screen estimator, the rest traced through the voxel grid, brought to the scene as it is
        this frame (only moved parts voxelised again); ``source`` is the low band's G-buffer
        level. ``texture('low')`` shows the product."""
        grid = voxel_constants(settings, self.scene.bounds, self.view, constants.d_max)
        self.voxel_constants = grid
        near = None
        if grid.far_start > 0:
            near = self.bands["low"].render(source, near_constants(settings, constants))
            clock.lap("low_near")
        self.low_near = near
        self.voxelizer.render(self.gbuffer, grid)
        clock.lap("voxelize")
        self.bands["low"] = self.voxel_band
        pair = (self.voxelizer.counts, self.voxelizer.colours)
        return self.voxel_band.render(source, constants, pair, grid, near)

    # ------------------------------------------------------------------------------------------
    def texture(self, name: str) -> moderngl.Texture:
        """The last frame's texture ``name`` as the viewer and ``animate`` show it: "final"
        (linear RGB), "combined" (RGB bleeding, A obscurance), "position", "normal", or a band
        name (that band's own, unfiltered map)."""
        if name in BANDS:
            return self.bands[name].output
        return {
            "final": self.combiner.final,
            "combined": self.combiner.output,
            "position": self.gbuffer.position,
            "normal": self.gbuffer.normal,
        }[name]

    @_current
    def read_maps(self, settings: SSOSettings) -> Maps:
        """Read the last frame back into :class:`Maps` (``settings`` as given to render)."""
        if not self._bands_kept:
            raise RuntimeError("read_maps needs a frame rendered with keep_bands=True")
        g = read_gbuffer(self.gbuffer)
        bands = {b: read_texture(t) for b, t in zip(BANDS, self.combiner.bands, strict=True)}
        comb = read_texture(self.combiner.output)
        final = read_texture(self.combiner.final, 3)
        diag = self.scene.diagonal if self.scene is not None else 0.0
        resolved = settings if self.scene is None else settings.resolved(diag)
        resolved = resolved.replace(low_source=self.low_source)  # the source that drew it
        return Maps(
            position=g["position"],
            normal=g["normal"],
            albedo=g["albedo"],
            mask=g["mask"],
            **{b: bands[b][:, :, 3] for b in BANDS},
            **{f"{b}_rgb": bands[b][:, :, :3] for b in BANDS},
            obscurance=comb[:, :, 3],
            obscurance_rgb=comb[:, :, :3],
            final=final,
            view=self.view.astype(np.float32),
            projection=self.projection.astype(np.float32),
            settings=resolved.to_json(),
            timings_ms=dict(self.timings_ms),
        )

    @_current
    def _image_pass_objects(self) -> list:
        return [
            *(p for family in self._band_passes.values() for p in family.values()),
            *self.temporals.values(),
            *self.filters.values(),
            *self.levels.values(),
            self.combiner,
            self.voxelizer,
            self.voxel_band,
        ]

    @_current
    def release(self) -> None:
        """Free every GL object this renderer made."""
        self.gbuffer.release()
        for p in self._image_pass_objects():
            p.release_all()
        self.programs.clear()


# The low band's sources (choices are data, docs/algorithm.md 3.3), by settings.low_source.
LOW_SOURCES = {
    LowSource.SCREEN: Renderer._screen_low,
    LowSource.VOXELS: Renderer._voxel_low,
}
