// Temporal pass: one band blended with its history, reprojected from the previous frame, at the
// band's own resolution, between the band pass and its filter (docs/algorithm.md, "Temporal
// accumulation").
// Reads:  u_band (this frame's band: rgb = obscurance with bleeding, a = scalar; 1 = open);
//         u_position, u_normal, u_motion: the G-buffer level the band was computed on
//         (gbuffer.frag / downsample.frag: motion xy = the displacement, in this level's
//         texels, of the point the texel holds; z = previous view depth, w = valid; with
//         SSO_CAMERA_MOTION, a still scene, no u_motion: the same from the camera's matrices);
//         u_history (the accumulated band of the previous frame), u_history_position
//         (xyz = previous camera-space position, w = history length n in frames, 0 = none),
//         u_history_normal; the TemporalConstants block.
// Writes: 0: the accumulated band (u_band's layout); 1: (position, new history length);
//         2: the normal's octahedral code: the next frame's history. Background texels:
//         u_band, length 0.
// Not from Sunyer et al. 2010 (the paper recomputes every frame from scratch). Reverse
// reprojection caching (Nehab, Sander, Lawrence, Tatarchuk, Isidoro, Graphics Hardware 2007):
// P's position in the previous frame, from its motion vector, is looked up in the history
// (below full size a texel holds one point of its block, not its centre; the history holds it
// at the texel too, so the texel centre moved by the point's motion is where to look, and the
// previous position unprojected there is off the point by less than half a texel sideways,
// well inside the plane test's tau = 1 texel),
//   - bilinearly over the 2 x 2 history texels around it, each weighted by whether it is the
//     same surface (the per-tap test of SVGF, Schied et al., HPG 2017): Tukey's biweight of its
//     distance from P's previous position along its own normal, in units of tau level texels
//     at P's previous depth (the plane test of combine.frag and filter.frag), times the
//     agreement of its normal with P's, turned into the previous camera space, to the power
//     2^SSO_TEMPORAL_NORMAL_SQUARINGS. A disocclusion (a wall an object uncovered) finds only
//     the object's texels there, a plane away by its thickness: no weight, no history;
//   - clamped into the range of this frame's band over the (2 SSO_TEMPORAL_CLAMP_RADIUS + 1)^2
//     texels around P (Karis, "High-Quality Temporal Supersampling", SIGGRAPH 2014):
//     history the present no longer shows (the contact shadow of an object that moved away) is
//     pulled to the nearest value it does show instead of fading over many frames;
//   - blended as an exponential moving average that starts as the plain mean of the frames so
//     far: n = min(n_history + 1, SSO_TEMPORAL_FRAMES), result = (1 - 1/n) history + (1/n) band.
//     n_history is the mean length of the taps that are the same surface, times
//     min(1, total / coverage), total being the part of the bilinear footprint that is P's
//     surface: a footprint that is at least `coverage` (one half) P's surface keeps its whole
//     history (a coarse texel beside a crease), one that barely touches it (the wall beside the
//     silhouette of an object that moved off it) or only half agrees (a normal turned by 30
//     degrees) counts as proportionally shorter, and the present weighs more.
// The NumPy twin is obscurances.twins.temporal; keep the two in step.

#ifndef SSO_TEMPORAL_FRAMES
#define SSO_TEMPORAL_FRAMES 16
#endif
#ifndef SSO_TEMPORAL_NORMAL_SQUARINGS
#define SSO_TEMPORAL_NORMAL_SQUARINGS 3
#endif
#ifndef SSO_TEMPORAL_CLAMP_RADIUS
#define SSO_TEMPORAL_CLAMP_RADIUS 2
#endif
#ifndef SSO_CAMERA_MOTION
#define SSO_CAMERA_MOTION 0
#endif

#include "temporal_constants"
#include "normal.glsl"

// Read-only images, not samplers: the same texels, far cheaper reads on llvmpipe (passes/base.py).
layout(rgba32f) readonly uniform image2D u_band;
layout(rgba32f) readonly uniform image2D u_position;
layout(rg16f) readonly uniform image2D u_normal;  // octahedral (normal.glsl)
#if !SSO_CAMERA_MOTION
layout(rgba32f) readonly uniform image2D u_motion;
#endif
layout(rgba32f) readonly uniform image2D u_history;
layout(rgba32f) readonly uniform image2D u_history_position;
layout(rg16f) readonly uniform image2D u_history_normal;  // octahedral, like u_normal

layout(location = 0) out vec4 out_band;
layout(location = 1) out vec4 out_position;
layout(location = 2) out vec2 out_normal;

void main() {
    ivec2 pixel = ivec2(gl_FragCoord.xy);
    vec4 center = imageLoad(u_position, pixel);
    vec4 current = imageLoad(u_band, pixel);
    if (center.w == 0.0) {  // background: no history to keep
        out_band = current;
        out_position = vec4(0.0);
        out_normal = vec2(0.0);
        return;
    }
    vec3 p = center.xyz;
    vec3 n = sso_decode_normal(imageLoad(u_normal, pixel).xy);
    ivec2 size = imageSize(u_position);

    // The range of the present around P. Background texels hold 1 (open): they can only widen
    // the range upward beside a silhouette, never hide a contact shadow that has gone, and
    // not fetching positions to skip them saves a third of this pass on llvmpipe.
    vec4 lo = current, hi = current;
    for (int dy = -SSO_TEMPORAL_CLAMP_RADIUS; dy <= SSO_TEMPORAL_CLAMP_RADIUS; ++dy) {
        for (int dx = -SSO_TEMPORAL_CLAMP_RADIUS; dx <= SSO_TEMPORAL_CLAMP_RADIUS; ++dx) {
            ivec2 q = pixel + ivec2(dx, dy);
            // Selects, not `continue` (obscurance.frag says why); off screen the load is
            // invalid and unused.
            bool inside = all(greaterThanEqual(q, ivec2(0))) && all(lessThan(q, size));
            vec4 v = imageLoad(u_band, q);
            lo = inside ? min(lo, v) : lo;
            hi = inside ? max(hi, v) : hi;
        }
    }

    // P in the previous frame: its texel coordinate c there, and its camera-space position.
    float length_history = 0.0;
    vec4 history = vec4(0.0);
#if SSO_CAMERA_MOTION
    // A still scene: P moved only by the camera's motion, so its motion vector is P projected by
    // the previous camera less P projected by this one (in this level's texels, as the motion
    // target and downsample.frag give it), with no motion target and no second transform per
    // vertex in the G-buffer pass. The NumPy twin is obscurances.twins.camera_motion.
    vec4 hp4 = vec4(p, 1.0);
    vec4 c_prev = vec4(dot(reproject[0], hp4), dot(reproject[1], hp4), dot(reproject[2], hp4),
                       dot(reproject[3], hp4));
    vec4 c_now = vec4(dot(project[0], hp4), dot(project[1], hp4), dot(project[2], hp4),
                      dot(project[3], hp4));
    vec4 m = vec4(0.0);
    if (c_prev.w > 0.0) {
        vec2 shift = (c_prev.xy / c_prev.w - c_now.xy / c_now.w) / ndc_scale;
        m = vec4(shift, c_prev.w, 1.0);
    }
#else
    vec4 m = imageLoad(u_motion, pixel);
#endif
    if (m.w != 0.0) {
        vec2 c = vec2(pixel) + 0.5 + m.xy;
        float d = m.z;
        vec3 p_prev = vec3((c * ndc_scale - 1.0) * unproject * d, -d);
        vec3 n_prev = vec3(dot(rotation[0].xyz, n), dot(rotation[1].xyz, n),
                           dot(rotation[2].xyz, n));
        float inv_sigma = focal_px / (tau * d);  // 1 / the world width of tau texels at d
        vec2 t = c - 0.5;  // in texel-centre coordinates
        ivec2 i0 = ivec2(floor(t));
        vec2 f = t - vec2(i0);
        vec4 sum = vec4(0.0);
        float total = 0.0;
        for (int j = 0; j < 2; ++j) {
            for (int i = 0; i < 2; ++i) {
                ivec2 q = i0 + ivec2(i, j);
                bool inside = all(greaterThanEqual(q, ivec2(0))) && all(lessThan(q, size));
                vec4 hp = imageLoad(u_history_position, q);
                vec3 hn = sso_decode_normal(imageLoad(u_history_normal, q).xy);
                float plane = abs(dot(p_prev - hp.xyz, hn)) * inv_sigma;
                float on_plane = max(1.0 - plane * plane, 0.0);
                float agree = max(dot(n_prev, hn), 0.0);
                for (int s = 0; s < SSO_TEMPORAL_NORMAL_SQUARINGS; ++s) agree *= agree;
                float same = (on_plane * on_plane) * agree;
                float w = (i == 1 ? f.x : 1.0 - f.x) * (j == 1 ? f.y : 1.0 - f.y) * same;
                // hp.w = 0: no history there; w = 0: another surface. Selects, not `continue`.
                bool used = inside && hp.w != 0.0 && w != 0.0;
                sum += used ? w * imageLoad(u_history, q) : vec4(0.0);
                total += used ? w : 0.0;
                length_history += used ? w * hp.w : 0.0;
            }
        }
        if (total > 0.0) {
            history = clamp(sum / total, lo, hi);
            length_history *= min(total, coverage) / (coverage * total);
        }
    }
    float frames = min(length_history + 1.0, float(SSO_TEMPORAL_FRAMES));
    float alpha = 1.0 / frames;
    out_band = length_history > 0.0 ? (1.0 - alpha) * history + alpha * current : current;
    out_position = vec4(p, frames);
    out_normal = imageLoad(u_normal, pixel).xy;  // its code, copied exactly
}
