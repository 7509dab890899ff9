// G-buffer pass, vertex stage.
// Reads:  in_position (world), optional in_normal, in_color (linear RGB), in_uv;
//         SSO_MOTION: in_prev_position, the vertex's world position in the previous frame (the
//         same buffer as in_position for a part that did not move), u_prev_view and
//         u_prev_projection, the previous frame's camera.
// Writes: camera-space position (and normal, colour, uv) for gbuffer.frag; SSO_MOTION: the
//         vertex's clip position in the previous frame.
// Follows: Sunyer et al. 2010, section 3, first (deferred) step. The motion vectors are the
// usual ones of temporal reprojection (Nehab et al., "Accelerating Real-Time Shading with
// Reverse Reprojection Caching", Graphics Hardware 2007; Karis, SIGGRAPH 2014): both frames'
// transforms applied to each vertex, the difference taken per fragment.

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

uniform mat4 u_view;
uniform mat4 u_projection;

in vec3 in_position;
out vec3 v_position;
#if SSO_SMOOTH_NORMALS
in vec3 in_normal;
out vec3 v_normal;
#endif
#if SSO_VERTEX_COLORS
in vec3 in_color;
out vec3 v_color;
#endif
#if SSO_TEXTURED
in vec2 in_uv;
out vec2 v_uv;
#endif
#if SSO_MOTION
uniform mat4 u_prev_view;
uniform mat4 u_prev_projection;
in vec3 in_prev_position;
// Interpolated perspective-correctly like every varying: the previous clip position of the
// very surface point each fragment shows (it is an affine function of the point on the
// triangle in both frames).
out vec4 v_prev_clip;
#endif

void main() {
    vec4 p = u_view * vec4(in_position, 1.0);
    v_position = p.xyz;
    gl_Position = u_projection * p;
#if SSO_SMOOTH_NORMALS
    // The view matrix is a rigid motion, so its upper 3x3 transforms normals too.
    v_normal = mat3(u_view) * in_normal;
#endif
#if SSO_VERTEX_COLORS
    v_color = in_color;
#endif
#if SSO_TEXTURED
    v_uv = in_uv;
#endif
#if SSO_MOTION
    v_prev_clip = u_prev_projection * (u_prev_view * vec4(in_prev_position, 1.0));
#endif
}
