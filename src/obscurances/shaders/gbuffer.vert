// G-buffer pass, vertex stage.
// Reads:  in_position (world), optional in_normal, in_color (linear RGB), in_uv.
// Writes: camera-space position (and normal, colour, uv) for gbuffer.frag.
// Follows: Sunyer et al. 2010, section 3, first (deferred) step.

#ifndef SSO_SMOOTH_NORMALS
#define SSO_SMOOTH_NORMALS 0
#endif
#ifndef SSO_VERTEX_COLORS
#define SSO_VERTEX_COLORS 0
#endif
#ifndef SSO_TEXTURED
#define SSO_TEXTURED 0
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
}
