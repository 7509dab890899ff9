// G-buffer pass, fragment stage: one draw, two render targets (MRT; three with SSO_MOTION).
// Reads:  interpolated camera-space position, optional smooth normal, vertex colour, uv;
//         u_base_color (linear RGB), u_texture (sRGB texture, decoded by the sampler), or for a
//         part of one colour u_albedo_code.
// Writes: 0: position  xyz camera space, w = the albedo's code (albedo.glsl), >= 1 where a
//                      surface is (the clear leaves w = 0)
//         1: normal    unit camera-space normal facing the camera, octahedral (normal.glsl)
//         2: motion    (SSO_MOTION) xy = previous window position - current one, in pixels,
//                      z = the point's view depth (-z) in the previous frame, w = 1 where that
//                      is in front of the previous camera (0: no history can match)
// Follows: Sunyer et al. 2010, section 3. The paper makes flat normals in a geometry shader
// (smooth normals let curved surfaces occlude themselves). We take the same per-face normal from
// screen-space derivatives instead: the interpolated camera-space position of every fragment of a
// triangle lies on that triangle's plane, so dFdx and dFdy of it span the plane and their cross
// product is the face normal, exactly as a geometry shader would compute it from the three
// vertices, without the geometry stage (which is slow on software rasterisers).

#ifndef SSO_SMOOTH_NORMALS
#define SSO_SMOOTH_NORMALS 0
#endif
#ifndef SSO_VERTEX_COLORS
#define SSO_VERTEX_COLORS 0
#endif
#ifndef SSO_TEXTURED
#define SSO_TEXTURED 0
#endif
#ifndef SSO_MOTION
#define SSO_MOTION 0
#endif

#if SSO_VERTEX_COLORS || SSO_TEXTURED
uniform vec3 u_base_color;
#else
// A part of one colour: its code, encoded once per draw (GBufferPass, with
// codecs.encode_albedo, the twin of sso_encode_albedo): per fragment it cost time
// (docs/performance.md, "Measurements behind choices in the code").
uniform float u_albedo_code;
#endif
#if SSO_TEXTURED
uniform sampler2D u_texture;
#endif

#include "albedo.glsl"
#include "normal.glsl"

in vec3 v_position;
#if SSO_SMOOTH_NORMALS
in vec3 v_normal;
#endif
#if SSO_VERTEX_COLORS
in vec3 v_color;
#endif
#if SSO_TEXTURED
in vec2 v_uv;
#endif
#if SSO_MOTION
uniform vec2 u_size;  // the targets' size in pixels
in vec4 v_prev_clip;
layout(location = 2) out vec4 out_motion;
#endif

layout(location = 0) out vec4 out_position;
layout(location = 1) out vec2 out_normal;

void main() {
    // Not normalised: the octahedral code divides by the vector's own length (normal.glsl).
#if SSO_SMOOTH_NORMALS
    vec3 n = v_normal;
    // Two-sided: a back face shows its other side.
    if (!gl_FrontFacing) n = -n;
#else
    vec3 n = cross(dFdx(v_position), dFdy(v_position));
    // Derivative order fixes the sign by screen orientation, not winding: turn it to the viewer.
    if (dot(n, v_position) > 0.0) n = -n;
#endif
#if SSO_VERTEX_COLORS || SSO_TEXTURED
    vec3 albedo = u_base_color;
#if SSO_VERTEX_COLORS
    albedo *= v_color;
#endif
#if SSO_TEXTURED
    albedo *= texture(u_texture, v_uv).rgb;
#endif
    out_position = vec4(v_position, sso_encode_albedo(albedo));
#else
    out_position = vec4(v_position, u_albedo_code);
#endif
    out_normal = sso_encode_normal(n);
#if SSO_MOTION
    // clip.w = -z: the previous view depth, > 0 in front of the previous camera.
    if (v_prev_clip.w > 0.0) {
        vec2 prev = (v_prev_clip.xy / v_prev_clip.w * 0.5 + 0.5) * u_size;
        out_motion = vec4(prev - gl_FragCoord.xy, v_prev_clip.w, 1.0);
    } else {
        out_motion = vec4(0.0);
    }
#endif
}
