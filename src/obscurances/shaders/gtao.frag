// GTAO: one band by the analytic cosine-weighted integral between two horizons per slice.
// Reads:  u_position (xyz camera space, w = the albedo's code, 0 on background), u_normal
//         (octahedral flat normal), the BandConstants and PeerConstants blocks.
// Writes: rgba = visibility (no colour bleeding: grey), 1 = fully open.
// Follows: Jimenez, Wu, Pesce, Jarabo, "Practical Realtime Strategies for Accurate Indirect
//          Occlusion" (SIGGRAPH 2016 course, ATVI-TR-16-01):
//   slices     - SSO_SLICES planes through the view vector V, turned per pixel (sso_pattern);
//                in each, the normal projected on the slice, n_p, at angle gamma from V;
//   horizons   - per side, SSO_STEPS samples out to d_max projected at P (quadratic spacing,
//                jittered); a sample's horizon cosine cos(angle of S - P from V) is pulled toward
//                the side's lowest horizon by the falloff (1 up to 1 - range of d_max, linearly
//                0 at d_max: XeGTAO's; SSO_FALLOFF_TRANSFER: the band's transfer), and the
//                side's horizon rises to it, or sinks toward it by thickness_blend when it is
//                lower (the report's thickness heuristic); no bitmask;
//   integral   - visibility of a slice |n_p| (a(h0) + a(h1)), a(h) = (cos gamma + 2 h sin gamma
//                - cos(2 h - gamma)) / 4 with each horizon clamped to the hemisphere of n_p
//                (the report's eq. 10), averaged over the slices.
// The NumPy twin is obscurances.twins.gtao; keep the two in step.

#include "band_constants"
#include "peer_constants"
#include "transfer.glsl"
#include "pattern.glsl"
#include "normal.glsl"
#include "falloff.glsl"

layout(rgba32f) readonly uniform image2D u_position;
layout(rg16f) readonly uniform image2D u_normal;  // octahedral (normal.glsl)

layout(location = 0) out vec4 out_obscurance;

const float SSO_PI = 3.14159265;

// XeGTAO's fast arc cosine (Intel 2021, XeGTAO.h, XeGTAO_FastACos): |error| 9e-3 rad at most
// (a fine grid over [-1, 1]), a third of a sector of the horizon estimator's 32; the same
// polynomial in the NumPy twin (a library acos loses its last bits differently near 1).
float sso_fast_acos(float x) {
    float r = (-0.156583 * abs(x) + 0.5 * SSO_PI) * sqrt(1.0 - abs(x));
    return x >= 0.0 ? r : SSO_PI - r;
}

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
    vec3 view = normalize(-p);
    float radius = clamp(radius_scale * d_max * focal_px / (-p.z), min_radius_px, max_radius_px);
    vec3 pattern = sso_pattern(pixel);
    float turn = atan(pattern.y, pattern.x) * (0.5 / SSO_PI) + 0.5;

    float visibility = 0.0;
    for (int k = 0; k < SSO_SLICES; ++k) {
        float phi = SSO_PI * (float(k) + turn) / float(SSO_SLICES);
        vec2 dir = vec2(cos(phi), sin(phi));
        vec3 omega = vec3(dir, 0.0);
        vec3 side_axis = normalize(omega - view * dot(omega, view));
        vec3 plane_normal = cross(side_axis, view);
        vec3 np = n - plane_normal * dot(n, plane_normal);
        float np_len = length(np);
        float gamma = atan(dot(np, side_axis), dot(np, view));
        float horizon[2];
        for (int side = 0; side < 2; ++side) {
            float sgn = side == 0 ? -1.0 : 1.0;
            float low = cos(gamma + sgn * 0.5 * SSO_PI);  // the tangent plane's horizon cosine
            float h = low;
            bool alive = true;
            for (int j = 0; j < SSO_STEPS; ++j) {
                float x = (float(j) + pattern.z) / float(SSO_STEPS);
                float t = 1.0 + (radius - 1.0) * x * x;
                ivec2 q = ivec2(floor(vec2(pixel) + 0.5 + sgn * dir * t));
                alive = alive && all(greaterThanEqual(q, ivec2(0))) && all(lessThan(q, size));
                vec4 s = imageLoad(u_position, q);  // off screen: an invalid load, unused
                vec3 v = s.xyz - p;
                float d = length(v);
                float w = sso_falloff(d, clamp(d * falloff_mul + falloff_add, 0.0, 1.0));
                float c = mix(low, dot(v, view) / max(d, 1e-30), w);
                float next = c > h ? c : mix(h, c, thickness_blend);
                h = alive && s.w != 0.0 ? next : h;
            }
            // The angle from V, negative on the -dir side, clamped to n_p's hemisphere.
            float a = sgn * sso_fast_acos(clamp(h, -1.0, 1.0));
            horizon[side] = gamma + clamp(a - gamma, -0.5 * SSO_PI, 0.5 * SSO_PI);
        }
        float arc = 0.0;
        for (int side = 0; side < 2; ++side) {
            float hh = horizon[side];
            arc += 0.25 * (cos(gamma) + 2.0 * hh * sin(gamma) - cos(2.0 * hh - gamma));
        }
        visibility += np_len * arc;
    }
    out_obscurance = vec4(clamp(visibility / float(SSO_SLICES), 0.0, 1.0));
}
