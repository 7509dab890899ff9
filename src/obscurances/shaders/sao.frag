// Alchemy AO / SAO: one band by a spiral of taps on a depth mip chain.
// Reads:  u_position (xyz camera space, w = the albedo's code, 0 on background), u_normal
//         (octahedral flat normal), the BandConstants and PeerConstants blocks.
// Writes: rgba = A (no colour bleeding: grey), 1 = fully open.
// Follows: the Alchemy estimator (McGuire, Osman, Bukowski, Hennessy, HPG 2011) as Scalable
//          Ambient Obscurance writes it (McGuire, Mara, Luebke, HPG 2012, and its reference code):
//   taps       - SSO_SAMPLES taps on a spiral of SSO_SPIRAL_TURNS turns, tap i at the fraction
//                alpha = (i + 0.5) / N of the screen radius (d_max projected at P), at the angle
//                alpha x turns x 2 pi plus a per-pixel spin (sso_pattern; SAO: a pixel hash);
//   mips       - a tap at an offset of 2^(m + SSO_LOG_MAX_OFFSET) pixels or more reads mip m
//                (at most SSO_MAX_MIP) of a point mip chain made as SAO's: each texel of level
//                m + 1 is the child (2x + (y & 1), 2y + (x & 1)) of level m (its rotated grid).
//                A point mip holds its chosen full-size texel, so the chain is read as that
//                texel of the band's own G-buffer level: the same values, no extra textures;
//   estimator  - A = max(0, 1 - sigma (5 / N) sum f^3 max(v.n - beta, 0) / (v.v + eps)), f =
//                max(R^2 - v.v, 0) / R^2 (SSO_FALLOFF_OWN), or f^3 replaced by the band's
//                transfer (SSO_FALLOFF_TRANSFER); lengths over d_max (settings.peers).
// The NumPy twin is obscurances.twins.sao; keep the two in step.

#include "band_constants"
#include "peer_constants"
#include "transfer.glsl"
#include "pattern.glsl"
#include "normal.glsl"
#include "falloff.glsl"

layout(rgba32f) readonly uniform image2D u_position;
layout(rg16f) readonly uniform image2D u_normal;  // octahedral (normal.glsl)

layout(location = 0) out vec4 out_obscurance;

const float SSO_TAU = 6.2831853;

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
    float spin = atan(pattern.y, pattern.x);
    float r2 = d_max * d_max;

    float sum = 0.0;
    for (int i = 0; i < SSO_SAMPLES; ++i) {
        float alpha = (float(i) + 0.5) / float(SSO_SAMPLES);
        float angle = alpha * (float(SSO_SPIRAL_TURNS) * SSO_TAU) + spin;
        float offset = alpha * radius;
        ivec2 q = ivec2(floor(vec2(pixel) + 0.5 + offset * vec2(cos(angle), sin(angle))));
        int level = clamp(findMSB(int(offset)) - SSO_LOG_MAX_OFFSET, 0, SSO_MAX_MIP);
        ivec2 m = q >> level;  // the tap's texel in mip `level`, then down to its full-size one
        for (int l = 0; l < level; ++l) {
            m = 2 * m + ivec2(m.y & 1, m.x & 1);
        }
        bool inside = all(greaterThanEqual(q, ivec2(0))) && all(lessThan(m, size));
        vec4 s = imageLoad(u_position, m);  // off screen: an invalid load, unused
        vec3 v = s.xyz - p;
        float vv = dot(v, v);
        float vn = dot(v, n);
        float f = max(r2 - vv, 0.0) / r2;
        float w = sso_falloff(sqrt(vv), f * f * f);
        float term = w * max(vn - sao_bias, 0.0) / (vv + sao_epsilon) * d_max;
        sum += inside && s.w != 0.0 ? term : 0.0;
    }
    out_obscurance = vec4(max(0.0, 1.0 - sum * sao_intensity * (5.0 / float(SSO_SAMPLES))));
}
