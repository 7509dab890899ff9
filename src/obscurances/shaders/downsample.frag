// Downsample pass: the G-buffer at 1/SSO_SCALE resolution, for bands computed below full size.
// Reads:  u_position (w: albedo code and coverage, albedo.glsl), u_normal (octahedral,
//         normal.glsl) at full resolution
//         (see gbuffer.frag); SSO_MOTION:
//         u_motion (xy in full-size pixels, z previous view depth, w validity).
// Writes: the same two targets at ceil(size / SSO_SCALE): each texel is the covered full-size
//         texel of its SSO_SCALE x SSO_SCALE block nearest to the camera (first in scan order on
//         ties), or background when the whole block is background. SSO_MOTION: 2: that texel's
//         motion, xy its displacement in this level's texels (full-size motion / SSO_SCALE),
//         z and w as is.
// Why the displacement and not "previous position minus this texel's centre": the history of
// this level stores each texel's value at the texel, wherever in its block the point it holds
// lies, so the lookup must move from this texel by the point's own motion. Measured from the
// centre instead, a still camera read the history up to (SSO_SCALE - 1) / (2 SSO_SCALE) texels
// off, between neighbours, every frame, and the low band drifted brighter as it accumulated
// (default scene, 32 frames: +0.032 against the mean of the frames).
// Why a real texel and not an average: an average of positions or normals across a depth edge
// is a point on no surface, and the band pass would find occluders that do not exist. Taking
// the nearest keeps thin foreground detail, which the depth-aware upsampling then assigns back.
// The NumPy twin is obscurances.twins.downsample.

#ifndef SSO_SCALE
#define SSO_SCALE 2
#endif

// Read-only images, not samplers: the same texels, far cheaper reads on llvmpipe (passes/base.py).
layout(rgba32f) readonly uniform image2D u_position;
layout(rg16f) readonly uniform image2D u_normal;
#ifndef SSO_MOTION
#define SSO_MOTION 0
#endif
#if SSO_MOTION
layout(rgba32f) readonly uniform image2D u_motion;
layout(location = 2) out vec4 out_motion;
#endif

layout(location = 0) out vec4 out_position;
layout(location = 1) out vec2 out_normal;

void main() {
    ivec2 base = ivec2(gl_FragCoord.xy) * SSO_SCALE;
    ivec2 size = imageSize(u_position);
    ivec2 best = ivec2(-1);
    float best_depth = 0.0;
    for (int dy = 0; dy < SSO_SCALE; ++dy) {
        for (int dx = 0; dx < SSO_SCALE; ++dx) {
            ivec2 q = base + ivec2(dx, dy);
            if (q.x >= size.x || q.y >= size.y) continue;
            vec4 p = imageLoad(u_position, q);
            if (p.w == 0.0) continue;
            if (best.x < 0 || -p.z < best_depth) {
                best = q;
                best_depth = -p.z;
            }
        }
    }
    if (best.x < 0) {
        out_position = vec4(0.0);
        out_normal = vec2(0.0);
#if SSO_MOTION
        out_motion = vec4(0.0);
#endif
        return;
    }
    out_position = imageLoad(u_position, best);
    out_normal = imageLoad(u_normal, best).xy;
#if SSO_MOTION
    vec4 m = imageLoad(u_motion, best);
    out_motion = m.w == 0.0 ? vec4(0.0) : vec4(m.xy / float(SSO_SCALE), m.zw);
#endif
}
