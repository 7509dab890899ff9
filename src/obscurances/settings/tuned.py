"""Tuned constants of the passes, each with its reason and its source in a line or two
(measurements: docs/quality.md, docs/performance.md).
"""

from __future__ import annotations

# Lowest mean albedo that colour-bleeding normalisation divides by (see band_constants).
MIN_MEAN_ALBEDO = 0.02

# Two neighbouring depth-buffer pixels are one surface when their depths differ by at most this
# ratio: the height-field reference's silhouette rule (trace.py), which the horizon estimator
# applies per pixel of the gap between its samples.
SURFACE_DEPTH_RATIO = 1.05


# Upsampling tolerance (joint bilateral upsampling, Kopf et al. 2007, with the tangent-plane
# weight of depth-aware AO upsamplers such as HBAO's and Filament's): a band texel counts as the
# same surface when it lies within two band texels' width of the pixel's tangent plane (Tukey's
# biweight: full weight on the plane, none beyond); two, so that the 2x2 footprint of a curved or
# steeply slanted surface still finds its own texels.
UPSAMPLE_TAU = 2.0


# Filter tolerance: a neighbour counts as the same surface while it lies within FILTER_TAU band
# texels of P's tangent plane (the footprint of one band texel at P's depth, as UPSAMPLE_TAU);
# the weight falls to 0 there (Tukey's biweight), so nothing crosses a depth edge.
FILTER_TAU = 1.0
# Normal agreement: max(0, n·n_q)^8 (three squarings): 0.89 at 10°, 0.32 at 30°, 0.06 at 45°, so
# the filter stops at creases, where the obscurance changes fastest.
FILTER_NORMAL_SQUARINGS = 3
# Ridge of the filter's local line (tap², the guided filter's epsilon, He et al. 2010): the slope
# is cov(o, v) / (var(o) + ridge). A full window of radius 3 has var(o) = 2.5, a one-sided one 1,
# so a quarter leaves real windows nearly unbiased and stops a window of two taps (var 0.25)
# from extrapolating more than half the slope it sees. Chosen on the crease of
# tests/test_analytic.py: the depth of its profile with low/mid radius 3 is 0.131 unfiltered,
# 0.096 with a plain weighted mean, 0.113 with ridge 1 and 0.122 with 0.25.
FILTER_RIDGE = 0.25


# History tolerance: a history texel is the same surface as P's previous position while it lies
# within TEMPORAL_TAU band texels of that texel's tangent plane (Tukey's biweight, as the
# filter's FILTER_TAU): motion vectors are exact for rigid motion, so one texel is ample, and a
# disocclusion (the wall behind an object that moved) is farther by the object's depth.
TEMPORAL_TAU = 1.0
# Normal agreement of history and P: max(0, n·n_h)^8 (three squarings, as the filter's): 0.89 at
# 10°, 0.32 at 30°; a rolling sphere turns its facets by a few degrees a frame.
TEMPORAL_NORMAL_SQUARINGS = 3
# History is clamped into the range of the current frame's band over the (2r + 1)² texels
# around P (neighbourhood clamping, Karis, "High-Quality Temporal Supersampling", SIGGRAPH 2014):
# history that the present no longer supports (a contact shadow whose occluder moved away) is
# pulled to the nearest value the present still shows, not dragged for N frames. The range must
# be as wide as one frame's noise, or it biases a converged mean: the paper's estimator reads
# 1 (open) wherever a frame's samples find no occluder, so where occluders are rare all 9 texels
# of a 3 x 3 range can be 1 and pull the dark mean up. Measured on the default scene, still
# camera, 96 x 72, 12 frames, unfiltered: the mean offset from the frames' own mean is +0.011
# (high band) with radius 1, +0.003 with 2 (25 texels), +0.0006 with 3
# (test_still_accumulation_is_the_mean_of_its_frames); 2 costs 16 more band fetches a texel.
TEMPORAL_CLAMP_RADIUS = 2
# A history keeps its whole length where at least half of its bilinear footprint is P's surface
# (SVGF, Schied et al. 2017, keeps any history with valid taps; a coarse band texel beside a
# crease has a quarter to a half of its footprint on the other face every frame, and shortening
# it there each frame kept the low band's median history at 10 of 16 frames), and a
# proportionally shorter one below: the wall beside the silhouette of an object that moved off
# it reaches its history only through a sliver of the footprint, and starts nearly afresh.
TEMPORAL_COVERAGE = 0.5
