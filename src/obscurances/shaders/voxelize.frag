// Voxelisation, fragment stage: in the column of cells under this pixel, every cell the
// triangle's plane crosses within the pixel is tested exactly against the triangle, and each
// one it touches gets u_delta added to its count (imageAtomicAdd: +1 where a part is drawn, -1
// where it is drawn at the positions it left, so overlapping parts keep their cells) and, when
// adding, the triangle's colour (imageAtomicMax of its packed code, below). The grid persists
// between frames (VoxelizePass).
// Follows: Akenine-Moller, "Fast 3D Triangle-Box Overlap Testing", JGT 2001 (the separating-axis
//   test: the box's axes, the triangle's normal, the 9 cross products of edges and axes).
// Reads:  the triangle, its dominant axis and 2-D box (voxelize.geom, flat); u_base_color (linear
//         RGB), vertex colours, u_texture (sRGB, decoded by the sampler) as gbuffer.frag.
// Writes: u_counts (R32UI): triangles touching the cell; u_colours (the RGBA8 texture bound as
//         R32UI, the same 4 bytes, r lowest): rgb = sqrt of the linear albedo (a gamma-2 code,
//         as albedo.glsl), a = a scramble of that rgb code (sso_colour_code). A cell several
//         triangles touch keeps the largest code among theirs (imageAtomicMax): the same cell
//         whatever order llvmpipe's threads draw them in (an imageStore kept whichever landed
//         last, which varied from run to run). The scramble in the top byte makes the kept
//         colour an arbitrary one of the cell's, as the last writer was, not the bluest (the
//         plain rgb code's largest). A part removed from a cell it shares may leave its colour
//         there: occupancy is the counts' alone.
// The NumPy twin is obscurances.twins.voxelize.

#ifndef SSO_VERTEX_COLORS
#define SSO_VERTEX_COLORS 0
#endif
#ifndef SSO_TEXTURED
#define SSO_TEXTURED 0
#endif
#ifndef SSO_COUNT_UNIT
#define SSO_COUNT_UNIT 0
#endif
#ifndef SSO_COLOUR_UNIT
#define SSO_COLOUR_UNIT 1
#endif

#include "voxel_constants"

flat in vec3 g_v0;
flat in vec3 g_v1;
flat in vec3 g_v2;
flat in int g_axis;
flat in vec4 g_box;
#if SSO_VERTEX_COLORS
flat in vec3 g_c0;
flat in vec3 g_c1;
flat in vec3 g_c2;
#endif
#if SSO_TEXTURED
flat in vec2 g_t0;
flat in vec2 g_t1;
flat in vec2 g_t2;
flat in float g_lod;
uniform sampler2D u_texture;
#endif
uniform vec3 u_base_color;
uniform int u_delta;  // +1: the part drawn where it is; -1: where it was (VoxelizePass)
layout(r32ui, binding = SSO_COUNT_UNIT) uniform uimage3D u_counts;
// The colours' RGBA8 texture bound as R32UI (VoxelizePass._bind: formats of one size class).
layout(r32ui, binding = SSO_COLOUR_UNIT) uniform uimage3D u_colours;

// The triangle (relative to the cell's centre) touches the cell [-1/2, 1/2]^3 (closed).
bool sso_overlap(vec3 v0, vec3 v1, vec3 v2) {
    const float h = 0.5;
    vec3 lo = min(v0, min(v1, v2)), hi = max(v0, max(v1, v2));
    if (any(greaterThan(lo, vec3(h))) || any(lessThan(hi, vec3(-h)))) {
        return false;
    }
    vec3 e[3] = vec3[3](v1 - v0, v2 - v1, v0 - v2);
    vec3 n = cross(e[0], e[1]);
    if (abs(dot(n, v0)) > h * (abs(n.x) + abs(n.y) + abs(n.z))) {
        return false;
    }
    for (int i = 0; i < 3; ++i) {
        for (int k = 0; k < 3; ++k) {
            vec3 unit = vec3(k == 0, k == 1, k == 2);
            vec3 a = cross(e[i], unit);
            float p0 = dot(v0, a), p1 = dot(v1, a), p2 = dot(v2, a);
            float r = h * (abs(a.x) + abs(a.y) + abs(a.z));
            if (min(p0, min(p1, p2)) > r || max(p0, max(p1, p2)) < -r) {
                return false;
            }
        }
    }
    return true;
}

// Grid coordinates of (column u, column v, depth w) on the plane of `axis` (voxelize.geom).
ivec3 sso_unproject(ivec3 c, int axis) {
    return axis == 0 ? c.zxy : (axis == 1 ? c.yzx : c.xyz);
}

// The packed colour of a linear albedo: bytes r, g, b = round(255 sqrt(albedo)) (packUnorm4x8,
// GLSL 4.00 section 8.4), byte a = r xor g xor b with its bits reversed (bitfieldReverse), so
// that the largest packed code is decided first by the codes' lowest bits, which say nothing of
// a colour's hue or brightness. twins.voxelize.colour_code is its twin.
uint sso_colour_code(vec3 albedo) {
    uint rgb = packUnorm4x8(vec4(sqrt(clamp(albedo, 0.0, 1.0)), 0.0));
    return rgb | bitfieldReverse((rgb ^ (rgb >> 8) ^ (rgb >> 16)) & 0xFFu);
}

vec3 sso_albedo(vec2 q) {
    vec3 albedo = u_base_color;
#if SSO_VERTEX_COLORS || SSO_TEXTURED
    // Barycentric weights of the pixel centre, clamped onto the triangle (a widened triangle's
    // fragments lie beside it), for its colour and uv.
    vec2 p0 = g_axis == 0 ? g_v0.yz : (g_axis == 1 ? g_v0.zx : g_v0.xy);
    vec2 p1 = g_axis == 0 ? g_v1.yz : (g_axis == 1 ? g_v1.zx : g_v1.xy);
    vec2 p2 = g_axis == 0 ? g_v2.yz : (g_axis == 1 ? g_v2.zx : g_v2.xy);
    float area = (p1.x - p0.x) * (p2.y - p0.y) - (p1.y - p0.y) * (p2.x - p0.x);
    float b1 = ((q.x - p0.x) * (p2.y - p0.y) - (q.y - p0.y) * (p2.x - p0.x)) / area;
    float b2 = ((p1.x - p0.x) * (q.y - p0.y) - (p1.y - p0.y) * (q.x - p0.x)) / area;
    vec3 w = max(vec3(1.0 - b1 - b2, b1, b2), 0.0);
    w /= w.x + w.y + w.z;
#endif
#if SSO_VERTEX_COLORS
    albedo *= w.x * g_c0 + w.y * g_c1 + w.z * g_c2;
#endif
#if SSO_TEXTURED
    albedo *= textureLod(u_texture, w.x * g_t0 + w.y * g_t1 + w.z * g_t2, g_lod).rgb;
#endif
    return albedo;
}

void main() {
    ivec2 col = ivec2(gl_FragCoord.xy);
    // The pixel's square misses the triangle's box: a fragment of the widening alone.
    if (any(lessThan(vec2(col) + 1.0, g_box.xy)) || any(greaterThan(vec2(col), g_box.zw))) {
        discard;
    }
    ivec3 size = ivec3(dims.xyz);
    ivec3 uvw = g_axis == 0 ? size.yzx : (g_axis == 1 ? size.zxy : size.xyz);
    if (col.x >= uvw.x || col.y >= uvw.y) {
        discard;
    }
    // The plane's depth w over the pixel's square: w = w0 - (n_u (u - u0) + n_v (v - v0)) / n_w.
    vec3 n = cross(g_v1 - g_v0, g_v2 - g_v0);
    vec3 nr = g_axis == 0 ? n.yzx : (g_axis == 1 ? n.zxy : n.xyz);
    vec3 v0 = g_axis == 0 ? g_v0.yzx : (g_axis == 1 ? g_v0.zxy : g_v0.xyz);
    float su = -nr.x / nr.z, sv = -nr.y / nr.z;
    float w0 = v0.z + su * (float(col.x) - v0.x) + sv * (float(col.y) - v0.y);
    float w_lo = w0 + min(su, 0.0) + min(sv, 0.0), w_hi = w0 + max(su, 0.0) + max(sv, 0.0);
    int k0 = clamp(int(floor(w_lo)), 0, uvw.z - 1), k1 = clamp(int(floor(w_hi)), 0, uvw.z - 1);
    vec3 albedo = sso_albedo(gl_FragCoord.xy);
    uint code = sso_colour_code(albedo);
    // |su|, |sv| <= 1 on the dominant axis: at most 3 cells a column; 4 leaves room for rounding.
    for (int k = k0; k <= min(k1, k0 + 3); ++k) {
        ivec3 cell = sso_unproject(ivec3(col, k), g_axis);
        vec3 centre = vec3(cell) + 0.5;
        if (sso_overlap(g_v0 - centre, g_v1 - centre, g_v2 - centre)) {
            imageAtomicAdd(u_counts, cell, uint(u_delta));  // -1 wraps: modular arithmetic
            if (u_delta > 0) {
                imageAtomicMax(u_colours, cell, code);  // order-free: see the header
            }
        }
    }
}
