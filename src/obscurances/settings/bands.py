"""The bands' settings: :class:`BandSettings` (one frequency band's knobs, each declared once
with :func:`~.fields.setting`), the default bands and the paper's.
"""

from __future__ import annotations

from dataclasses import dataclass

from .fields import Estimator, Kind, LowSource, Widget, check_settings, setting

# Largest filter half-width (band pixels): 2 x 16 + 1 taps per axis is already far beyond what
# any band needs (the low band at 1/4 size and radius 16 spans 132 full-size pixels).
FILTER_MAX_RADIUS = 16


# Band knobs' methods: every estimator over the depth buffer reads the screen footprint; the voxel
# tracer marches world-space rays (shaders/voxel_obscurance.frag) and reads the samples and the
# limit angle, not the screen radius nor the horizon's slices.
_SCREEN = tuple(Estimator)
_SAMPLED = (Estimator.PAPER, Estimator.HEMISPHERE, LowSource.VOXELS, LowSource.AUTO)


@dataclass(frozen=True)
class BandSettings:
    """One frequency band of the obscurance map (the paper, section 3 and Figure 3).

    A band is the paper's algorithm run with its own acceptance cone, reach and screen footprint.
    ``dmax`` is relative to the scene's bounding-box diagonal so that any model renders sensibly
    untouched; ``dmax_abs`` overrides it in world units. Each field is declared once, with
    :func:`~.fields.setting`: its flag, TOML key, check and panel widget all read that.
    """

    enabled: bool = setting(
        True,
        "compute this band (off: it counts as fully open)",
        off_flag="--no-{prefix}",
        off_help="disable the {prefix} band (it counts as fully open)",
    )
    angle: float = setting(
        60.0,
        "limit angle between S - P and P's normal: samples inside it count",
        unit="degrees",
        lo=0.0,
        hi=90.0,
        lo_open=True,
        widget=Widget.SLIDER,
        applies=(*_SAMPLED, Estimator.HORIZON),
    )
    dmax: float = setting(
        0.05,
        "reach d_max as a fraction of the scene's bounding-box diagonal",
        unit="x diagonal",
        lo=0.0,
        hi=10.0,
        lo_open=True,
        overridden_by="dmax_abs",
    )
    dmax_abs: float | None = setting(
        None,
        "reach d_max in world units (overrides dmax)",
        kind=Kind.NUMBER,
        unit="world units",
        lo=0.0,
        lo_open=True,
        widget=Widget.LENGTH,
    )
    radius: float = setting(
        1.0,
        "screen sampling radius as a multiple of d_max projected at the pixel's depth",
        unit="x projected d_max",
        lo=0.0,
        hi=8.0,
        lo_open=True,
        applies=_SCREEN,
    )
    min_radius_px: float = setting(
        2.0, "smallest screen sampling radius", unit="pixels", lo=1.0, hi=4096.0, applies=_SCREEN
    )
    max_radius: float = setting(
        0.25,
        "largest screen sampling radius as a fraction of image height",
        unit="x height",
        lo=0.0,
        hi=4.0,
        lo_open=True,
        applies=_SCREEN,
    )
    samples: int = setting(
        12,
        "samples per pixel (estimators paper, hemisphere, ssao, sao; rays of --low-source voxels)",
        unit="samples",
        lo=1,
        hi=256,
        applies=(*_SAMPLED, Estimator.SSAO, Estimator.SAO),
    )
    slices: int = setting(
        2,
        "screen-space slices per pixel, each a plane through the view vector (estimators "
        "horizon, gtao; hbao: its two directions)",
        unit="slices",
        lo=1,
        hi=16,
        applies=(Estimator.HORIZON, Estimator.HBAO, Estimator.GTAO),
    )
    steps: int = setting(
        4,
        "samples per side of each slice (estimators horizon, hbao, gtao)",
        unit="steps",
        lo=1,
        hi=64,
        applies=(Estimator.HORIZON, Estimator.HBAO, Estimator.GTAO),
    )
    resolution: int = setting(
        1,
        "compute the band at 1/N of the image size in each direction, then upsample it "
        "depth- and normal-aware (low frequencies need fewer pixels)",
        unit="divisor",
        lo=1,
        hi=8,
    )
    filter_radius: int = setting(
        0,
        "half-width of the band's depth- and normal-aware smoothing filter, in the band's own "
        "pixels (0: off; 2 or more cancels the 4x4 rotation tile's pattern on a plane)",
        unit="band pixels",
        lo=0,
        hi=FILTER_MAX_RADIUS,
    )
    weight: float = setting(1.0, "weight of this band in the 'mean' combination", lo=0.0, hi=100.0)

    def validate(self, band: str) -> BandSettings:
        check_settings(self, band)
        return self

    def reach(self, diagonal: float) -> float:
        """d_max in world units for a scene of the given bounding-box diagonal."""
        return float(self.dmax_abs) if self.dmax_abs is not None else float(self.dmax) * diagonal


# Default bands. The paper gives no numbers; the reaches follow its description of what each band
# is for (section 1): high = relief and corners (short reach), mid = the larger parts of an
# object, low = objects on each other (long reach).
# The defaults are the horizon estimator's, chosen by docs/quality.md ("Estimators against both
# references"): no limit cone (90 degrees: the estimand is W(P) over the whole hemisphere), the
# slices and steps that the report measured within the frame cost (the f9b8da4 default's x 1.5:
# the high band, at full size, takes one slice of 3 steps a side and its filter at radius 1, the
# mid band one slice of 6; the low band, at 1/16 of the pixels, affords 2 of 8), each band at
# the resolution its
# frequency needs (XeGTAO, Filament and HBAO run AO at half resolution; MSSAO computes coarse
# scales on coarse buffers), upsampled depth- and normal-aware, and filtered where its noise
# shows (the filter cancels a per-pixel pattern from radius 2 on, settings.filter_plateau).
DEFAULT_LOW = BandSettings(
    angle=90.0,
    dmax=0.25,
    radius=1.0,
    max_radius=0.4,
    samples=12,
    slices=2,
    steps=8,
    resolution=4,
    filter_radius=3,
)
# The mid band at full size with one slice of 2 steps a side (it was 1 x 6 at half size): the
# structure the height field has, which half size lost in the upsampling (issue 20; measured
# against the height field at the frame cost in docs/voxels.md, "The mid band's structure").
DEFAULT_MID = BandSettings(
    angle=90.0,
    dmax=0.08,
    radius=1.0,
    max_radius=0.2,
    samples=8,
    slices=1,
    steps=2,
    resolution=1,
    filter_radius=2,
)
DEFAULT_HIGH = BandSettings(
    angle=90.0,
    dmax=0.02,
    radius=1.0,
    max_radius=0.1,
    samples=12,
    slices=1,
    steps=3,
    resolution=1,
    filter_radius=1,
)

# The paper's whole method (``SSOSettings.preset("paper")``, ``--preset paper``): its estimator,
# every band at full size, no filter, random numbers from a texture (the 4x4 tile), no temporal
# accumulation; limit angles, reaches and sample counts as docs/quality.md chose them for it
# (a joint grid over the three bands' angles put low 40, mid 70, high 65 degrees lowest on the
# combined map; mid at 8 samples: 12 bought nothing there).
PAPER_BANDS = {
    "low": BandSettings(angle=40.0, dmax=0.25, max_radius=0.4, samples=12),
    "mid": BandSettings(angle=70.0, dmax=0.08, max_radius=0.2, samples=8),
    "high": BandSettings(angle=65.0, dmax=0.02, max_radius=0.1, samples=12),
}
