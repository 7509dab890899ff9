// Combination pass: the three band maps, upsampled where needed, into the final obscurance map,
// and the lit image from it (composite.glsl).
// Reads:  u_position (w: albedo, albedo.glsl), u_normal (full-size G-buffer); per band:
//         u_<band> (rgb = obscurance with bleeding, a = scalar; 1 = open) at 1/k size, with
//         u_<band>_position, the downsampled positions it was computed from; CombineConstants,
//         CompositeConstants.
// Writes: 0: rgb = combined obscurance with bleeding, a = combined scalar obscurance;
//         1: the lit image, linear RGB (the background colour where no surface is);
//         2, 3, 4 (SSO_WRITE_BANDS): the low, mid and high bands at full size (maps.npz).
// Follows: Sunyer et al. 2010, section 1 ("the final map combines the three layers"); the paper
// does not say how, so SSO_COMBINE selects product, minimum or weighted mean (docs/algorithm.md).
// Bands below full size are upsampled with joint bilateral weights (Kopf et al. 2007): bilinear
// x distance from the pixel's tangent plane, so a band never leaks across a depth edge, nor far
// around a crease (a texel on the other face lies off P's plane by its distance to the crease).
// The plane weight is Tukey's biweight, not exp: on llvmpipe exp and pow made this pass twice
// as slow, and a normal weight on top cost a third more for what the plane distance rejects.
// The NumPy twins are obscurances.twins.combine and, for output 1, reference.composite.

#ifndef SSO_WRITE_BANDS
#define SSO_WRITE_BANDS 1
#endif

#include "combine_constants"
#include "composite.glsl"
#include "albedo.glsl"
#include "normal.glsl"

// Read-only images, not samplers: the same texels, far cheaper reads on llvmpipe (passes/base.py).
// Eight, the most GL 4.5 guarantees a fragment shader.
layout(rgba32f) readonly uniform image2D u_position;
layout(rg16f) readonly uniform image2D u_normal;  // octahedral (normal.glsl)
layout(rgba32f) readonly uniform image2D u_low;
layout(rgba32f) readonly uniform image2D u_mid;
layout(rgba32f) readonly uniform image2D u_high;
layout(rgba32f) readonly uniform image2D u_low_position;
layout(rgba32f) readonly uniform image2D u_mid_position;
layout(rgba32f) readonly uniform image2D u_high_position;

layout(location = 0) out vec4 out_obscurance;
layout(location = 1) out vec4 out_color;
#if SSO_WRITE_BANDS
layout(location = 2) out vec4 out_low;
layout(location = 3) out vec4 out_mid;
layout(location = 4) out vec4 out_high;
#endif

// Band b's texel and its G-buffer level's position texel. Images are opaque: GLSL 4.50 allows
// no format qualifier on a function parameter, and imageLoad needs one (the Khronos compiler
// rejects format-less image parameters), so each band is chosen by a constant index that the
// compiler folds once sso_upsample is inlined.
vec4 sso_band(int b, ivec2 q) {
    return b == 0 ? imageLoad(u_low, q) : (b == 1 ? imageLoad(u_mid, q) : imageLoad(u_high, q));
}

vec4 sso_band_position(int b, ivec2 q) {
    return b == 0 ? imageLoad(u_low_position, q)
                  : (b == 1 ? imageLoad(u_mid_position, q) : imageLoad(u_high_position, q));
}

ivec2 sso_band_size(int b) {
    return b == 0 ? imageSize(u_low) : (b == 1 ? imageSize(u_mid) : imageSize(u_high));
}

vec4 sso_upsample(int band, float k, ivec2 pixel, vec3 p, vec3 n) {
    if (k == 1.0) return sso_band(band, pixel);
    vec2 t = (vec2(pixel) + 0.5) / k - 0.5;  // pixel centre in band texel coordinates
    ivec2 i0 = ivec2(floor(t));
    vec2 f = t - vec2(i0);
    ivec2 last = sso_band_size(band) - 1;
    float sigma = tau * k * (-p.z) / focal_px;  // world width of tau band texels at P's depth
    vec4 sum = vec4(0.0);
    float total = 0.0;
    for (int j = 0; j < 2; ++j) {
        for (int i = 0; i < 2; ++i) {
            ivec2 q = clamp(i0 + ivec2(i, j), ivec2(0), last);
            vec4 bp = sso_band_position(band, q);
            float plane = abs(dot(bp.xyz - p, n)) / sigma;
            float bilinear = (i == 1 ? f.x : 1.0 - f.x) * (j == 1 ? f.y : 1.0 - f.y);
            // Tukey's biweight: exactly zero beyond sigma, so another surface never leaks in.
            float on_plane = max(1.0 - plane * plane, 0.0);
            // A select, not `continue`, for background texels (obscurance.frag says why).
            float w = bp.w != 0.0 ? bilinear * on_plane * on_plane : 0.0;
            sum += w * sso_band(band, q);
            total += w;
        }
    }
    // No texel of the 2x2 lies on P's surface (P is beside a silhouette, or on geometry thinner
    // than a band texel): take the texel of the surrounding 4x4 nearest P's tangent plane. The
    // loop's length is data-dependent on purpose: llvmpipe runs both sides of a branch for a
    // whole block of pixels, but leaves a loop as soon as no pixel needs another turn, so the
    // 0.4 % of pixels that need this search no longer make every pixel pay for it.
    int turns = total > 0.0 ? 0 : 16;
    float nearest = 1e30;
    vec4 fallback = vec4(1.0);
    for (int s = 0; s < turns; ++s) {
        ivec2 q = clamp(i0 + ivec2(s % 4 - 1, s / 4 - 1), ivec2(0), last);
        vec4 bp = sso_band_position(band, q);
        float plane = abs(dot(bp.xyz - p, n));
        if (bp.w != 0.0 && plane < nearest) {
            nearest = plane;
            fallback = sso_band(band, q);
        }
    }
    return total > 0.0 ? sum / total : fallback;
}

void main() {
    ivec2 pixel = ivec2(gl_FragCoord.xy);
    vec4 center = imageLoad(u_position, pixel);
    if (center.w == 0.0) {
        out_obscurance = vec4(1.0);
        out_color = background;
#if SSO_WRITE_BANDS
        out_low = out_mid = out_high = vec4(1.0);
#endif
        return;
    }
    vec3 p = center.xyz;
    vec3 n = sso_decode_normal(imageLoad(u_normal, pixel).xy);
    vec4 b[3];
    b[0] = sso_upsample(0, scales[0], pixel, p, n);
    b[1] = sso_upsample(1, scales[1], pixel, p, n);
    b[2] = sso_upsample(2, scales[2], pixel, p, n);
#if SSO_COMBINE == SSO_COMBINE_PRODUCT
    vec4 o = vec4(1.0);
    for (int i = 0; i < 3; ++i) if (weights[i] > 0.0) o *= b[i];
#elif SSO_COMBINE == SSO_COMBINE_MIN
    vec4 o = vec4(1.0);
    for (int i = 0; i < 3; ++i) if (weights[i] > 0.0) o = min(o, b[i]);
#else
    vec4 o = vec4(0.0);
    float w = 0.0;
    for (int i = 0; i < 3; ++i) { o += weights[i] * b[i]; w += weights[i]; }
    o = w > 0.0 ? o / w : vec4(1.0);
#endif
    out_obscurance = o;
    out_color = vec4(sso_composite(n, sso_decode_albedo(center.w), o.rgb), 1.0);
#if SSO_WRITE_BANDS
    out_low = b[0];
    out_mid = b[1];
    out_high = b[2];
#endif
}
