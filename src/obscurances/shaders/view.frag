// Viewer display pass: one renderer texture (or a reference comparison) to the window.
// Reads:  u_source - the view mode's texture (GL orientation, the size of the window);
//         u_position - G-buffer position (w = albedo code, 0 on background: albedo.glsl), for
//                      background, position, depth and albedo;
//         u_reference - a reference obscurance map (any size, sampled by uv; r = obscurance);
//         u_counts, u_colours - the low band's voxel grid (voxelize.frag), for the grid mode,
//                      with the VoxelConstants block (to_world, the grid) and u_inv_projection.
// Writes: display RGB into the default framebuffer. Linear colours (final, albedo) are
//         sRGB-encoded exactly like obscurances.color.linear_to_srgb, and factor maps
//         (obscurances, bleeding) are written as they are, like the PNGs of 'render'.
// Modes are the VIEW_* defines that obscurances.viewer.modes injects.

uniform int u_mode;
uniform sampler2D u_source;
uniform sampler2D u_position;
uniform sampler2D u_reference;
uniform vec2 u_range;   // position: (scene diagonal, 0); depth: (near, far)
uniform float u_gain;   // error view: error x gain saturates the colour
uniform vec3 u_background;  // map modes' background: obscurances.maps.MAP_BACKGROUND8 / 255
uniform mat4 u_inv_projection;  // the grid mode's camera rays

#include "voxel_constants"
// Image units: obscurances.viewer.modes.GRID_UNIT and the next.
layout(r32ui, binding = SSO_VOXEL_UNIT) readonly uniform uimage3D u_counts;
layout(rgba8, binding = SSO_VOXEL_UNIT + 1) readonly uniform image3D u_colours;
#include "voxel_march.glsl"

layout(location = 0) out vec4 out_color;

#include "albedo.glsl"
#include "normal.glsl"

vec3 view_srgb_encode(vec3 c) {
    c = clamp(c, 0.0, 1.0);
    return mix(c * 12.92, 1.055 * pow(c, vec3(1.0 / 2.4)) - 0.055, greaterThan(c, vec3(0.0031308)));
}

// Diverging error colour: white where SSO equals the reference, red where SSO is more open
// (brighter), blue where it is darker.
vec3 view_error_color(float e) {
    float k = clamp(abs(e) * u_gain, 0.0, 1.0);
    return e > 0.0 ? vec3(1.0, 1.0 - k, 1.0 - k) : vec3(1.0 - k, 1.0 - k, 1.0);
}

// The grid mode: the camera's ray through the grid, the first occupied cell in its colour (the
// linear albedo its code holds), each face direction a shade of its own so the cells read as
// blocks; black where the ray meets none. Twin: obscurances.twins.voxel_obscurance.voxel_view.
vec3 view_grid(ivec2 pixel) {
    vec2 ndc = 2.0 * (vec2(pixel) + 0.5) / vec2(textureSize(u_position, 0)) - 1.0;
    vec4 q = u_inv_projection * vec4(ndc, 1.0, 1.0);
    vec3 dc = normalize(q.xyz / q.w);
    vec3 d = normalize(vec3(dot(to_world[0].xyz, dc), dot(to_world[1].xyz, dc),
                            dot(to_world[2].xyz, dc)));
    vec3 eye = vec3(to_world[0].w, to_world[1].w, to_world[2].w);
    vec3 g0 = (eye - origin.xyz) / cell_size;
    float t;
    ivec3 cell;
    if (!sso_march(g0, d, 0.0, 1e30, t, cell)) {
        return vec3(0.0);
    }
    vec3 e = g0 + d * t - vec3(cell);  // the entry point in the cell, [0, 1] per axis
    vec3 gap = min(e, 1.0 - e);
    int axis = (gap.x <= gap.y && gap.x <= gap.z) ? 0 : (gap.y <= gap.z ? 1 : 2);
    float shade = axis == 1 ? 1.0 : (axis == 0 ? 0.8 : 0.6);
    vec3 sq = imageLoad(u_colours, cell).rgb;
    return view_srgb_encode(sq * sq * shade);
}

void main() {
    ivec2 pixel = ivec2(gl_FragCoord.xy);
    vec4 s = texelFetch(u_source, pixel, 0);
    bool covered = texelFetch(u_position, pixel, 0).w > 0.0;
    vec3 rgb;
    if (u_mode == VIEW_LINEAR_RGB) {
        rgb = view_srgb_encode(s.rgb);
    } else if (u_mode == VIEW_FACTOR_RGB) {  // maps: a background no map has, as the PNGs'
        rgb = covered ? clamp(s.rgb, 0.0, 1.0) : u_background;
    } else if (u_mode == VIEW_FACTOR_A) {
        rgb = covered ? vec3(clamp(s.a, 0.0, 1.0)) : u_background;
    } else if (u_mode == VIEW_POSITION) {
        rgb = covered ? clamp(0.5 + s.xyz / u_range.x, 0.0, 1.0) : vec3(0.0);
    } else if (u_mode == VIEW_NORMAL) {
        rgb = covered ? 0.5 + 0.5 * sso_decode_normal(s.xy) : vec3(0.0);  // octahedral
    } else if (u_mode == VIEW_ALBEDO) {  // u_source is the position texture
        rgb = covered ? view_srgb_encode(sso_decode_albedo(s.w)) : vec3(0.0);
    } else if (u_mode == VIEW_GRID) {
        rgb = view_grid(pixel);
    } else if (u_mode == VIEW_DEPTH) {
        float t = clamp((-s.z - u_range.x) / (u_range.y - u_range.x), 0.0, 1.0);
        rgb = covered ? vec3(1.0 - t) : vec3(0.0);  // near = white
    } else {
        vec2 uv = (vec2(pixel) + 0.5) / vec2(textureSize(u_source, 0));
        float ref = texture(u_reference, uv).r;
        if (u_mode == VIEW_REFERENCE) {
            rgb = vec3(clamp(ref, 0.0, 1.0));
        } else {  // VIEW_ERROR: SSO's combined obscurance (alpha) minus the reference
            rgb = covered ? view_error_color(s.a - ref) : vec3(0.0);
        }
    }
    out_color = vec4(rgb, 1.0);
}
