// Filter pass: one band's obscurance map smoothed depth- and normal-aware, at the band's own
// resolution, between the band pass and the combination. One axis per draw (SSO_FILTER_AXIS):
// FilterPass draws along x into an intermediate texture, then along y into its output.
// Reads:  u_band (rgb = obscurance with bleeding, a = scalar; 1 = open) at the band's size;
//         u_position (w > 0 on surfaces), u_normal (octahedral): the G-buffer level the band
//         was computed on;
//         the FilterConstants block (obscurances.settings).
// Writes: the filtered band, same layout; background texels keep their value.
// Follows: cross (joint) bilateral filtering (Eisemann & Durand 2004; Petschnigg et al. 2004),
// guided by the G-buffer rather than by the noisy values, as SSAO denoisers are (HBAO+,
// XeGTAO's depth-aware blur). It is not from Sunyer et al. 2010: it is there to hide the
// per-pixel sample pattern without more samples (docs/algorithm.md, "Per-band filter").
// Weight of the neighbour q at offset o in [-R, R] of texel P (reference.filter):
//   spatial  min(R + 1 - |o|, SSO_FILTER_PLATEAU): a trapezoid, i.e. a box as wide as the
//            4x4 rotation tile convolved with a second box (settings.filter_plateau). The first
//            box's spectrum is zero at the tile's period and its harmonics, so from R = 2 on the
//            tile is cancelled exactly on a plane; the second tapers the weights to the window's
//            edge. No exp (slow on llvmpipe, see combine.frag); a Gaussian would only damp it;
//   plane    max(0, 1 - x^2)^2, x = |dot(p_q - p, n)| / sigma, sigma = tau * (-p.z) / focal_px,
//            the world width of tau band texels at P's depth: the tangent-plane distance of the
//            combination's upsampling, but with Tukey's biweight, whose support ends at x = 1,
//            so a texel across a depth edge gets exactly zero weight rather than a small one;
//   normal   max(0, dot(n, n_q))^(2^SSO_FILTER_NORMAL_SQUARINGS): stops at creases, where the
//            obscurance changes fastest and a plane distance of one texel is not yet far.
// Estimate: not the weighted mean but a weighted least-squares line through the taps, read at
// o = 0 (local linear regression, Cleveland 1979; the ridge of the guided filter, He et al.
// 2010):  value = m_v - m_o * cov(o, v) / (var(o) + ridge), clamped to the values seen.
// Inside a surface the weights are symmetric, m_o = 0, and this is the weighted mean (tile
// cancellation included). At a crease or a silhouette only one side has weight; there a mean
// pulls P toward the far, open side and lightens exactly the contact shadows obscurances are for
// (the crease profile of tests/test_analytic.py loses a quarter of its depth), while the line
// follows the gradient to P. The ridge (tap^2) keeps a window of two or three taps from
// extrapolating a slope it cannot know; the clamp keeps the result within the taps' range.
// Why this form, on llvmpipe: every full-screen pass pays for reading its textures once, and
// each tap for three more fetches (position, normal, value), so the cost is the number of
// fetches. Separable: 2 (2R + 1) taps instead of (2R + 1)^2 for a 2-D window (49 at R = 3).
// A-trous (Dammertz et al. 2010) reaches far with few taps per level, but leaves the grid of its
// dilated kernels, the very structure this pass removes, and costs a draw per level. A compute
// shader that reads each texel once into shared memory was measured at twice the time of these
// two draws (llvmpipe runs work groups as coroutines around each barrier). The separable form
// can leak only along an L-shaped path of two same-surface steps, which on piecewise-planar
// geometry stays on the surface.
// The NumPy twin is obscurances.twins.filter; keep the two in step.

#ifndef SSO_FILTER_RADIUS
#define SSO_FILTER_RADIUS 3
#endif
#ifndef SSO_FILTER_NORMAL_SQUARINGS
#define SSO_FILTER_NORMAL_SQUARINGS 3
#endif
#ifndef SSO_FILTER_AXIS
#define SSO_FILTER_AXIS 0
#endif
#ifndef SSO_FILTER_PLATEAU
#define SSO_FILTER_PLATEAU 4
#endif

#include "filter_constants"
#include "normal.glsl"

// Read-only images, not samplers: the same texels, far cheaper reads on llvmpipe (passes/base.py).
layout(rgba32f) readonly uniform image2D u_band;
layout(rgba32f) readonly uniform image2D u_position;
layout(rg16f) readonly uniform image2D u_normal;  // octahedral (normal.glsl)

layout(location = 0) out vec4 out_band;

void main() {
    ivec2 pixel = ivec2(gl_FragCoord.xy);
    vec4 center = imageLoad(u_position, pixel);
    vec4 own = imageLoad(u_band, pixel);
    if (center.w == 0.0) {  // background: nothing to smooth
        out_band = own;
        return;
    }
    vec3 p = center.xyz;
    vec3 n = sso_decode_normal(imageLoad(u_normal, pixel).xy);
    ivec2 size = imageSize(u_position);
    float inv_sigma = focal_px / (tau * (-p.z));
    ivec2 step = SSO_FILTER_AXIS == 0 ? ivec2(1, 0) : ivec2(0, 1);
    // Weighted sums for the least-squares line v = a + b o: of w, w o, w o^2, w v, w o v.
    float s0 = 0.0, s1 = 0.0, s2 = 0.0;
    vec4 sv = vec4(0.0), sov = vec4(0.0);
    vec4 lo = own, hi = own;  // range of the values with weight (P's own always has some)
    for (int o = -SSO_FILTER_RADIUS; o <= SSO_FILTER_RADIUS; ++o) {
        ivec2 q = pixel + o * step;
        // Selects, not `continue`: llvmpipe runs every lane of a loop body whatever the branches,
        // and the masks of each `continue` cost more than what they skip (obscurance.frag).
        // Off screen, the loads are invalid and their values unused.
        bool inside = all(greaterThanEqual(q, ivec2(0))) && all(lessThan(q, size));
        vec4 s = imageLoad(u_position, q);
        float plane = abs(dot(s.xyz - p, n)) * inv_sigma;
        float near_plane = max(1.0 - plane * plane, 0.0);  // 0 across a depth edge
        float agree = max(dot(n, sso_decode_normal(imageLoad(u_normal, q).xy)), 0.0);
        for (int i = 0; i < SSO_FILTER_NORMAL_SQUARINGS; ++i) agree *= agree;  // 0 across a crease
        float spatial = float(min(SSO_FILTER_RADIUS + 1 - abs(o), SSO_FILTER_PLATEAU));
        // Background brings nothing.
        float w = inside && s.w != 0.0 ? spatial * (near_plane * near_plane) * agree : 0.0;
        bool used = w != 0.0;
        vec4 v = imageLoad(u_band, q);
        float fo = float(o);
        s0 += w;
        s1 += w * fo;
        s2 += w * fo * fo;
        sv += used ? w * v : vec4(0.0);
        sov += used ? (w * fo) * v : vec4(0.0);
        lo = used ? min(lo, v) : lo;
        hi = used ? max(hi, v) : hi;
    }
    if (s0 == 0.0) {
        out_band = own;
        return;
    }
    float m_o = s1 / s0;
    float var_o = s2 / s0 - m_o * m_o;
    vec4 m_v = sv / s0;
    vec4 cov = sov / s0 - m_o * m_v;
    out_band = clamp(m_v - m_o * cov / (var_o + ridge), lo, hi);
}
