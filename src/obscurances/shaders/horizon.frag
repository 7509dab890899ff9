// Horizon pass: one frequency band of obscurances, a consistent estimator of
//   W(P) = (1/pi) integral over the hemisphere of rho(d(P, w) / d_max) c(w) cos(theta) dw
// over the depth buffer seen as a height field (docs/algorithm.md, "The horizon estimator").
// Reads:  u_position (xyz camera space, w = the albedo's code, albedo.glsl, 0 on background),
//         u_normal (octahedral flat normal), the BandConstants block (obscurances.settings).
// Writes: rgb = obscurance with colour bleeding, a = scalar obscurance; 1 = fully open.
// Follows:
//   slices     - the hemisphere as a fan of planes through the view vector V, each the plane of
//                one screen-space line through P, cosine-weighted by the slice form of GTAO
//                (Jimenez, Wu, Pesce, Jarabo 2016, eqs. 3-10): a direction at angle theta from V
//                in a slice weighs |n_p| cos(theta - gamma) |sin theta|, gamma the angle of the
//                normal projected on the slice, n_p; whole slice |n_p| (cos gamma + gamma sin gamma).
//   sectors    - each slice cut into SSO_SECTORS sectors of equal cosine-weighted measure (the
//                closed-form cumulative of that weight), so a sector's share is a bit count; the
//                sectors' centres are jittered per pixel, so the expected share of a range of
//                angles is its exact measure (visibility bitmasks: Therrien, Levesque, Gilet,
//                "Screen Space Indirect Lighting with Visibility Bitmask", 2023).
//   occluders  - stepping out from P along each side, the surface between two consecutive
//                samples closes the angles between them when they are one surface (depth ratio
//                at most SURFACE_DEPTH_RATIO per pixel, the height-field reference's silhouette
//                rule); each sample also closes the angles down to its back face `thickness`
//                behind it (thickness 0: thin shells, as the height-field reference assumes).
//                Screen order is distance order along every direction (a ray projects to a
//                monotone screen path), so the first closer of a sector is its nearest hit: it
//                weighs 1 - rho(d / d_max) c, with d the segment's mean distance from P; the
//                rest of the slice is open (weighs 0). Hits beyond d_max close sectors as open.
//   limit angle- directions farther than the limit angle from n count as open (90: none).
// The NumPy twin is obscurances.twins.horizon; keep the two in step.

#ifndef SSO_SLICES
#define SSO_SLICES 2
#endif
#ifndef SSO_STEPS
#define SSO_STEPS 4
#endif
#ifndef SSO_THICK
#define SSO_THICK 1
#endif
#ifndef SSO_SKIP_FLAT
#define SSO_SKIP_FLAT 0
#endif
#define SSO_SECTORS 32

#include "band_constants"
#include "transfer.glsl"
#include "pattern.glsl"
#include "albedo.glsl"
#include "normal.glsl"
#include "occluder.glsl"

layout(rgba32f) readonly uniform image2D u_position;
layout(rg16f) readonly uniform image2D u_normal;  // octahedral (normal.glsl)

layout(location = 0) out vec4 out_obscurance;

const float SSO_PI = 3.14159265;
const float SSO_GOLDEN = 0.618034;  // fract(phi): decorrelates the slices' step jitters

// The cumulative cosine weight of a slice from its lower end gamma - pi/2 up to theta, over the
// whole slice: the antiderivative of cos(t - gamma) |sin t| is G(t) = (2 t sin gamma -
// cos(2 t - gamma)) / 4 for t >= 0 and -G(t) below.
struct Slice {
    float gamma, sin_gamma, cos_gamma, g_lo, g_0, inv_whole, lo, hi;
};

// The share below the direction at angle t, given cos t and sin t (no trigonometry per step:
// cos(2t - gamma) = (cos^2 t - sin^2 t) cos gamma + 2 sin t cos t sin gamma).
float sso_share_at(Slice s, float t, float c, float sn) {
    float g = 0.25 * (2.0 * t * s.sin_gamma -
                      ((c * c - sn * sn) * s.cos_gamma + 2.0 * sn * c * s.sin_gamma));
    float below = t <= 0.0 ? s.g_lo - g : s.g_lo - 2.0 * s.g_0 + g;
    return t <= s.lo ? 0.0 : (t >= s.hi ? 1.0 : below * s.inv_whole);
}

float sso_share_below(Slice s, float theta) {
    return sso_share_at(s, theta, cos(theta), sin(theta));
}

// Arc cosine, Abramowitz & Stegun 4.4.45 (Hastings): |error| <= 7e-5 rad, far below a sector.
float sso_acos(float x) {
    float a = abs(x);
    float r = sqrt(1.0 - a) * (1.5707288 + a * (-0.2121144 + a * (0.0742610 - 0.0187293 * a)));
    return x >= 0.0 ? r : SSO_PI - r;
}

// The share below direction v on one side of the slice (side -1 or +1): its angle from V in the
// slice plane, on that side's half-turn, so a direction past the back of the hemisphere clamps
// to its own side's end.
float sso_share_of(Slice s, vec3 v, vec3 side_axis, vec3 view, float side) {
    float x = dot(v, view);
    float y = max(side * dot(v, side_axis), 0.0);
    float inv = inversesqrt(max(x * x + y * y, 1e-30));
    float c = x * inv;
    float t = side * sso_acos(c);
    return sso_share_at(s, t, c, side * y * inv);
}

// Sectors whose centres (k + zeta) / SSO_SECTORS lie in [a, b], as bits.
uint sso_sectors(float a, float b, float zeta) {
    int first = max(0, int(ceil(a * float(SSO_SECTORS) - zeta)));
    int last = min(SSO_SECTORS - 1, int(floor(b * float(SSO_SECTORS) - zeta)));
    return last < first ? 0u : (0xFFFFFFFFu >> uint(SSO_SECTORS - 1 - (last - first))) << uint(first);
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

    // Screen reach: d_max projected at P's depth, as in obscurance.frag.
    float radius = clamp(radius_scale * d_max * focal_px / (-p.z), min_radius_px, max_radius_px);
    vec3 pattern = sso_pattern(pixel);  // cos, sin of a turn; a jitter in [0, 1)
    float turn = atan(pattern.y, pattern.x) * (0.5 / SSO_PI) + 0.5;

    vec4 closed = vec4(0.0);  // slice-weighted sum of closed shares x (1 - rho c, 1 - rho)
    float total = 0.0;  // sum of the slices' weights
    for (int k = 0; k < SSO_SLICES; ++k) {
        float phi = SSO_PI * (float(k) + turn) / float(SSO_SLICES);
        vec2 dir = vec2(cos(phi), sin(phi));
        // The slice plane holds V and the screen line's direction (square pixels).
        vec3 omega = vec3(dir, 0.0);
        vec3 side_axis = normalize(omega - view * dot(omega, view));
        vec3 plane_normal = cross(side_axis, view);
        vec3 np = n - plane_normal * dot(n, plane_normal);
        float np_len = length(np);
        Slice s;
        float nx = dot(np, view), ny = dot(np, side_axis);
        s.gamma = atan(ny, nx);
        float inv_len = 1.0 / max(np_len, 1e-6);
        s.sin_gamma = ny * inv_len;  // no trigonometry: n_p's own components
        s.cos_gamma = nx * inv_len;
        s.lo = s.gamma - 0.5 * SSO_PI;
        s.hi = s.gamma + 0.5 * SSO_PI;
        s.g_lo = 0.25 * (2.0 * s.lo * s.sin_gamma + s.cos_gamma);  // cos(2 lo - gamma) = -cos gamma
        s.g_0 = -0.25 * s.cos_gamma;
        float whole = s.cos_gamma + s.gamma * s.sin_gamma;
        s.inv_whole = 1.0 / max(whole, 1e-6);
        // The limit cone meets the slice in |theta - gamma| <= alpha; none below 90 degrees.
        float open_lo = 0.0, open_hi = 1.0;
        if (cos_limit > 1e-6) {  // uniform: the whole draw takes one side
            float alpha = acos(clamp(cos_limit * inv_len, -1.0, 1.0));
            open_lo = sso_share_below(s, s.gamma - alpha);
            open_hi = sso_share_below(s, s.gamma + alpha);
        }
        float jitter = fract(pattern.z + float(k) * SSO_GOLDEN);
        float zeta = fract(jitter + turn);

        uint occupied = 0u;
        vec4 slice_closed = vec4(0.0);
        for (int side = -1; side <= 1; side += 2) {
            float tangent = side < 0 ? 0.0 : 1.0;  // the share at P's tangent plane
            float prev_share = tangent, prev_depth = -p.z, prev_d = 0.0, prev_t = 0.0;
            bool prev_ok = true, alive = true;
            for (int j = 0; j < SSO_STEPS; ++j) {
                // Quadratic spacing (XeGTAO's sample distribution power 2): dense near P.
                float x = (float(j) + jitter) / float(SSO_STEPS);
                float t = 1.0 + (radius - 1.0) * x * x;
                ivec2 q = ivec2(floor(vec2(pixel) + 0.5 + float(side) * dir * t));
                alive = alive && all(greaterThanEqual(q, ivec2(0))) && all(lessThan(q, size));
                vec4 sp = imageLoad(u_position, q);  // off screen: an invalid load, unused
                bool ok = alive && sp.w != 0.0;
                vec3 v = sp.xyz - p;
                float d = length(v);
#if SSO_SKIP_FLAT
                // A loop of at most one turn where a select would do: llvmpipe runs both sides
                // of a select for every lane, but leaves a loop as soon as no lane of the block
                // needs a turn (combine.frag's fallback), and a tap on P's own plane (most taps
                // of a short reach on a flat surface) needs no share. Where a band reaches far the
                // loop costs more than it skips (passes/horizon.py says when; measured:
                // docs/performance.md, "Measurements behind choices in the code").
                float share = tangent;
                for (int once = dot(v, n) > bias ? 1 : 0; once > 0; --once)
                    share = sso_share_of(s, v, side_axis, view, float(side));
#else
                float share = dot(v, n) > bias
                    ? sso_share_of(s, v, side_axis, view, float(side))
                    : tangent;
#endif
                float a = share, b = share;
#if SSO_THICK
                vec3 back = v * inv_thickness + normalize(sp.xyz);  // toward the back face
                float back_share = sso_share_of(s, back, side_axis, view, float(side));
                a = min(a, back_share);
                b = max(b, back_share);
#endif
                float depth = -sp.z;
                bool linked = ok && prev_ok &&
                    max(depth, prev_depth) <=
                        min(depth, prev_depth) * exp(log_depth_ratio * (t - prev_t));
                a = linked ? min(a, prev_share) : a;
                b = linked ? max(b, prev_share) : b;
                float dist = linked ? 0.5 * (d + prev_d) : d;  // the segment's mean
                uint mark = ok ? sso_sectors(max(a, open_lo), min(b, open_hi), zeta) : 0u;
                float fresh = float(bitCount(mark & ~occupied));
                occupied |= mark;
                vec3 c = sso_occluder_colour(sso_decode_albedo(max(sp.w, 1.0)));
                vec4 lit = dist < d_max ? sso_transfer(dist / d_max) * vec4(c, 1.0) : vec4(1.0);
                slice_closed += fresh * (vec4(1.0) - lit);
                prev_ok = ok;
                prev_share = share;
                prev_depth = depth;
                prev_d = d;
                prev_t = t;
            }
        }
        float weight = np_len * whole;
        closed += weight * (1.0 / float(SSO_SECTORS)) * slice_closed;
        total += weight;
    }
    out_obscurance = total > 0.0 ? vec4(1.0) - closed / total : vec4(1.0);
}
