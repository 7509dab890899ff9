// HBAO: one band by the horizon angle above the tangent plane along screen directions.
// Reads:  u_position (xyz camera space, w = the albedo's code, 0 on background), u_normal
//         (octahedral flat normal), the BandConstants and PeerConstants blocks.
// Writes: rgba = 1 - AO (no colour bleeding: grey), 1 = fully open.
// Follows: Bavoil, Sainz, Dimitrov, "Image-Space Horizon-Based Ambient Occlusion" (SIGGRAPH 2008
//          talk): for each of 2 x SSO_SLICES directions in the screen (both sides of each slice
//          line, turned per pixel by sso_pattern), the tangent angle t of P's tangent plane
//          along it, raised by the angle bias; then SSO_STEPS steps out to d_max projected at P
//          (jittered), and each sample S whose elevation h (the angle of S - P above the view
//          plane, camera-space z up) exceeds the horizon so far adds W(r) (sin h - sin h_prev):
//          AO = (1 / N_d) sum over directions of sum W(r_i) (sin h_i - sin h_{i-1}), with the
//          paper's attenuation W(r) = 1 - r^2 / R^2 (SSO_FALLOFF_OWN) or the band's transfer.
// The NumPy twin is obscurances.twins.hbao; keep the two in step.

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
    float radius = clamp(radius_scale * d_max * focal_px / (-p.z), min_radius_px, max_radius_px);
    vec3 pattern = sso_pattern(pixel);
    float turn = atan(pattern.y, pattern.x) * (0.5 / SSO_PI) + 0.5;

    float ao = 0.0;
    for (int k = 0; k < SSO_SLICES; ++k) {
        float phi = SSO_PI * (float(k) + turn) / float(SSO_SLICES);
        for (int side = -1; side <= 1; side += 2) {
            vec2 dir = float(side) * vec2(cos(phi), sin(phi));
            // The tangent plane's elevation along dir: T = (dir, t_z) with n . T = 0.
            float tangent = atan(-dot(n.xy, dir), max(n.z, 1e-4)) + angle_bias;
            float horizon = tangent;
            float sin_horizon = sin(tangent);
            bool alive = true;
            for (int j = 0; j < SSO_STEPS; ++j) {
                float t = 1.0 + (radius - 1.0) * (float(j) + pattern.z) / float(SSO_STEPS);
                ivec2 q = ivec2(floor(vec2(pixel) + 0.5 + dir * t));
                alive = alive && all(greaterThanEqual(q, ivec2(0))) && all(lessThan(q, size));
                vec4 s = imageLoad(u_position, q);  // off screen: an invalid load, unused
                vec3 v = s.xyz - p;
                float r = length(v);
                float elevation = atan(v.z, length(v.xy));
                bool ok = alive && s.w != 0.0 && r < d_max && elevation > horizon;
                float sin_elevation = sin(elevation);
                float w = sso_falloff(r, 1.0 - r * r / (d_max * d_max));
                ao += ok ? w * (sin_elevation - sin_horizon) : 0.0;
                horizon = ok ? elevation : horizon;
                sin_horizon = ok ? sin_elevation : sin_horizon;
            }
        }
    }
    out_obscurance = vec4(clamp(1.0 - ao / float(2 * SSO_SLICES), 0.0, 1.0));
}
