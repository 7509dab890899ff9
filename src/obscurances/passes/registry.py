"""The estimator registry: one entry per estimator of a band, keyed by its name.

An entry gives the estimator's pass class (and so its shader and #defines function), its NumPy
twin, the settings it reads (from the settings' own declarations: each names the estimators it
applies to), the sample counts its source publishes and its line in the docs.
The renderer draws a band with ``ESTIMATORS[name].pass_class``; the twins' tests, the settings'
help and the benchmarks read the same table. A new estimator is its own files, sharing one stem
(``passes/STEM.py``, ``shaders/STEM.frag``, ``twins/STEM.py``, ``tests/test_STEM.py``), its
member of :class:`~obscurances.settings.Estimator`, and one entry here
(``tests/test_registry.py`` checks all of that).
"""

from __future__ import annotations

import dataclasses
import importlib
from collections.abc import Callable
from dataclasses import dataclass, field

from ..settings import BANDS, Estimator, SSOSettings
from ..settings.fields import specs
from .band import BandPass
from .gtao import GTAOPass
from .hbao import HBAOPass
from .horizon import HorizonPass
from .obscurance import ObscurancePass
from .sao import SAOPass
from .ssao import SSAOPass


@dataclass(frozen=True)
class EstimatorEntry:
    """One estimator of a band.

    ``stem``: the name its pass module, shader, twin and test share. ``published``: band
    settings giving its source's own sample counts (:meth:`published_settings`). ``source``:
    what it follows; ``doc``: one line for the docs and ``--help``. Which settings it reads is
    :meth:`knobs`, from the settings' declarations.
    """

    name: str
    pass_class: type[BandPass]
    stem: str
    source: str
    doc: str
    published: dict[str, int] = field(default_factory=dict)

    @property
    def estimator(self) -> Estimator:
        return Estimator[self.name.upper()]

    def knobs(self, settings_class: type = SSOSettings) -> tuple[str, ...]:
        """The fields of ``settings_class`` (SSOSettings, or BandSettings for a band's knobs)
        whose declaration applies to this estimator: what its band reads."""
        return tuple(s.name for s in specs(settings_class) if s.applies_to([self.estimator]))

    @property
    def defines(self) -> Callable:
        """The function from :class:`~obscurances.settings.BandConstants` to its #defines."""
        return self.pass_class.DEFINES

    @property
    def shader(self) -> str:
        return self.pass_class.FRAGMENT

    @property
    def twin(self) -> Callable:
        """Its NumPy twin, ``obscurances.twins.STEM.STEM`` (imported on first use: the twins
        are the specification the tests read, not something a frame needs)."""
        module = importlib.import_module(f"{__package__.rpartition('.')[0]}.twins.{self.stem}")
        return getattr(module, self.stem)

    def published_settings(self, settings: SSOSettings) -> SSOSettings:
        """``settings`` with this estimator and, in every band, its source's sample counts."""
        out = settings.replace(estimator=self.estimator)
        for b in BANDS:
            out = dataclasses.replace(
                out, **{b: dataclasses.replace(out.band(b), **self.published)}
            )
        return out


#: Every estimator of a band, by name (the lower-case name of its :class:`Estimator` member).
ESTIMATORS: dict[str, EstimatorEntry] = {
    e.name: e
    for e in (
        EstimatorEntry(
            "paper",
            ObscurancePass,
            "obscurance",
            "Sunyer, Gumbau, Chover, Sbert, Screen Space Obscurances (CEIG 2010)",
            "the paper's: the mean of rho over the accepted samples in a disk",
        ),
        EstimatorEntry(
            "hemisphere",
            ObscurancePass,
            "obscurance",
            "Sunyer et al. 2010, every sample counted (open ones as rho = 1)",
            "the paper's samples, every one counted, open ones as 1",
        ),
        EstimatorEntry(
            "horizon",
            HorizonPass,
            "horizon",
            "GTAO's slices (Jimenez et al. 2016) with visibility bitmasks (Therrien et al. 2023)",
            "slices of the depth buffer with sector bitmasks, the band's transfer and bleeding",
        ),
        EstimatorEntry(
            "ssao",
            SSAOPass,
            "ssao",
            "Mittring, Finding Next Gen: CryEngine 2 (SIGGRAPH 2007 course)",
            "Crytek SSAO: points in a sphere compared with the depth buffer",
            {"samples": 16},
        ),
        EstimatorEntry(
            "hbao",
            HBAOPass,
            "hbao",
            "Bavoil, Sainz, Dimitrov, Image-Space Horizon-Based Ambient Occlusion (SIGGRAPH 2008)",
            "HBAO: the horizon angle along 2 x slices screen directions, attenuated",
            {"slices": 4, "steps": 6},
        ),
        EstimatorEntry(
            "sao",
            SAOPass,
            "sao",
            "McGuire et al., Alchemy AO (HPG 2011) and Scalable Ambient Obscurance (HPG 2012)",
            "Alchemy AO / SAO: a spiral of taps on a depth mip chain",
            {"samples": 11},
        ),
        EstimatorEntry(
            "gtao",
            GTAOPass,
            "gtao",
            "Jimenez, Wu, Pesce, Jarabo, Practical Realtime Strategies for Accurate Indirect "
            "Occlusion (SIGGRAPH 2016 course)",
            "GTAO: the analytic cosine-weighted integral between two horizons per slice",
            {"slices": 1, "steps": 6},
        ),
    )
}


def estimator_entry(estimator: Estimator | str) -> EstimatorEntry:
    """The registry's entry of an :class:`Estimator` member or its name."""
    name = estimator.name.lower() if isinstance(estimator, Estimator) else str(estimator).lower()
    return ESTIMATORS[name]
