// Obscurance pass: one frequency band of Screen Space Obscurances.
// Reads:  u_position (xyz camera space, w = the linear diffuse colour's code, albedo.glsl, 0 on
//         background), u_normal (unit camera-space flat normal), the BandConstants block
//         (obscurances.settings).
// Writes: rgb = obscurance with colour bleeding, a = scalar obscurance; 1 = fully open.
//         Background pixels are skipped and written as (1, 1, 1, 1).
// Follows: Sunyer, Gumbau, Chover, Sbert, "Screen Space Obscurances" (CEIG 2010), section 3:
//   sampling   - random neighbours of P in image space (no 3-D sample points, no reprojection),
//                in a disk whose radius is d_max projected at P's depth, clamped; the kernel is
//                rotated per pixel, and with the hash and ign patterns its radii jittered
//                within their rings, by sso_pattern (pattern.glsl, SSO_PATTERN);
//   acceptance - angle(S - P, n_P) < limit angle, |S - P| < d_max (and S above P's tangent plane
//                by `bias`, our addition against float noise on flat surfaces);
//   transfer   - rho(|S - P| / d_max), see transfer.glsl;
//   colour     - each accepted occluder adds rho * its diffuse colour (mixed toward white by
//                1 - bleeding), as colour-bleeding obscurances do (Mendez, Sbert, Cata 2003),
//                relative to the scene's mean albedo when albedo_scale = 1 / mean albedo,
//                scaled down to at most 1 per channel (hue kept): an occluder never sends
//                more light than an open direction;
//   final      - SSO_ESTIMATOR_PAPER: sum / accepted count (1 where none is accepted);
//                SSO_ESTIMATOR_HEMISPHERE: open samples count as rho = 1, sum / all samples.
// The NumPy twin is obscurances.twins.obscurance; keep the two in step.

#ifndef SSO_SAMPLES
#define SSO_SAMPLES 8
#endif
#ifndef SSO_TILE
#define SSO_TILE 4
#endif

#include "band_constants"
#include "transfer.glsl"
#include "pattern.glsl"
#include "albedo.glsl"
#include "normal.glsl"
#include "occluder.glsl"

// Read-only images, not samplers: the same texels, far cheaper reads on llvmpipe (passes/base.py).
layout(rgba32f) readonly uniform image2D u_position;
layout(rg16f) readonly uniform image2D u_normal;  // octahedral (normal.glsl)

layout(location = 0) out vec4 out_obscurance;

void main() {
    ivec2 pixel = ivec2(gl_FragCoord.xy);
    vec4 center = imageLoad(u_position, pixel);
    if (center.w == 0.0) {  // background: nothing to light
        out_obscurance = vec4(1.0);
        return;
    }
    vec3 p = center.xyz;
    vec3 n = sso_decode_normal(imageLoad(u_normal, pixel).xy);
    ivec2 size = imageSize(u_position);

    // Screen radius: d_max projected at P's depth, so the sampled neighbourhood covers the same
    // world-space reach near and far (the paper's distance-adaptive sampling).
    float radius = clamp(radius_scale * d_max * focal_px / (-p.z), min_radius_px, max_radius_px);
    vec3 pattern = sso_pattern(pixel);  // cos, sin of the rotation; radius stratum offset
    vec2 rot = pattern.xy;

    vec4 sum = vec4(0.0);  // rgb: colour, a: scalar obscurance (the paper's 4-channel sum)
    float accepted = 0.0;  // the paper's divisor
    for (int i = 0; i < SSO_SAMPLES; ++i) {
        vec2 k = kernel[i].xy;
#if SSO_PATTERN != SSO_PATTERN_TILE
        // Radius jitter per pixel: the sample stays in its equal-area ring i, r^2 in
        // [i/N, (i+1)/N), at fract(u_i + offset) across it instead of u_i (a Cranley-Patterson
        // rotation of the jitter alone; shifting r^2 itself would move samples out of the rings
        // their golden-angle spacing was made for, and costs 10 % more error).
        float t = (float(i) + fract(kernel[i].w + pattern.z)) / float(SSO_SAMPLES);
        k *= sqrt(t / kernel[i].z);
#endif
        vec2 offset = vec2(rot.x * k.x - rot.y * k.y, rot.y * k.x + rot.x * k.y) * radius;
        ivec2 q = ivec2(floor(vec2(pixel) + 0.5 + offset));
        vec4 s = imageLoad(u_position, q);  // off screen: an invalid load, its value unused
        vec3 v = s.xyz - p;
        float d = length(v);
        float h = dot(v, n);
        // Accepted: on screen, a surface (not background), inside d_max, inside the limit angle
        // and above P's tangent plane by the bias. A select, not `continue`: llvmpipe runs every
        // lane of a loop body whatever the branches, and its masks for each `continue` cost more
        // than the few operations they skip (docs/performance.md, "Measurements behind ...").
        bool inside = all(greaterThanEqual(q, ivec2(0))) && all(lessThan(q, size));
        bool ok = inside && s.w != 0.0 && d < d_max && h > d * cos_limit && h > bias;
        float rho = sso_transfer(d / d_max);
        vec3 c = sso_occluder_colour(sso_decode_albedo(s.w));
        sum += ok ? vec4(rho * c, rho) : vec4(0.0);
        accepted += ok ? 1.0 : 0.0;
    }
#if SSO_ESTIMATOR == SSO_ESTIMATOR_PAPER
    out_obscurance = accepted > 0.0 ? sum / accepted : vec4(1.0);
#else
    out_obscurance = (sum + vec4(float(SSO_SAMPLES) - accepted)) / float(SSO_SAMPLES);
#endif
}
