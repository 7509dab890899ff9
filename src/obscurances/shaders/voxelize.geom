// Voxelisation, geometry stage: each triangle projected on the plane of its dominant axis (the
// axis its normal is closest to, so the projection is largest and every column of cells the
// triangle crosses is a pixel) and widened by half a pixel, so that the rasteriser makes a
// fragment in every column the triangle touches (conservative rasterisation).
// Follows: Crassin & Green, "Octree-Based Sparse Voxelization Using the GPU Hardware
//   Rasterizer", OpenGL Insights, 2012 (dominant axis, triangle expansion); the expansion moves
//   each edge's line out by half a pixel's L1 extent, h (|a| + |b|) for the line a x + b y + c,
//   which holds the Minkowski sum of the triangle and a pixel (Hasselgren, Akenine-Moller,
//   Ohlsson, "Conservative Rasterization", GPU Gems 2, 2005), and intersects adjacent lines.
// Reads:  the triangle in grid units (voxelize.vert); VoxelConstants.dims.
// Writes: the widened triangle in the viewport (one pixel per column of cells, the grid's
//         largest side square), and, flat, the triangle itself, its axis and its 2-D box for
//         voxelize.frag, which tests each cell exactly.

#ifndef SSO_VERTEX_COLORS
#define SSO_VERTEX_COLORS 0
#endif
#ifndef SSO_TEXTURED
#define SSO_TEXTURED 0
#endif

#include "voxel_constants"

layout(triangles) in;
layout(triangle_strip, max_vertices = 3) out;

in vec3 v_grid[];
flat out vec3 g_v0;
flat out vec3 g_v1;
flat out vec3 g_v2;
flat out int g_axis;
flat out vec4 g_box;  // the projected triangle's bounding box: min xy, max xy
#if SSO_VERTEX_COLORS
in vec3 v_color[];
flat out vec3 g_c0;
flat out vec3 g_c1;
flat out vec3 g_c2;
#endif
#if SSO_TEXTURED
in vec2 v_uv[];
flat out vec2 g_t0;
flat out vec2 g_t1;
flat out vec2 g_t2;
uniform vec2 u_texture_size;
flat out float g_lod;
#endif

// A grid point's coordinates on the plane of `axis` (the two others, in cyclic order).
vec2 sso_project(vec3 p, int axis) {
    return axis == 0 ? p.yz : (axis == 1 ? p.zx : p.xy);
}

void main() {
    vec3 a = v_grid[0], b = v_grid[1], c = v_grid[2];
    vec3 n = cross(b - a, c - a);
    vec3 an = abs(n);
    if (an.x + an.y + an.z == 0.0) {
        return;  // degenerate: no area, no cell
    }
    int axis = (an.x >= an.y && an.x >= an.z) ? 0 : (an.y >= an.z ? 1 : 2);
    vec2 p[3] = vec2[3](sso_project(a, axis), sso_project(b, axis), sso_project(c, axis));
    float area = (p[1].x - p[0].x) * (p[2].y - p[0].y) - (p[1].y - p[0].y) * (p[2].x - p[0].x);
    float s = area >= 0.0 ? 1.0 : -1.0;
    // Edge lines, positive inside; each moved out by half a pixel (a hair more, so that a pixel
    // centre on the widened edge is not lost to the rasteriser's tie rule).
    vec3 line[3];
    for (int i = 0; i < 3; ++i) {
        vec3 l = s * cross(vec3(p[i], 1.0), vec3(p[(i + 1) % 3], 1.0));
        l.z += 0.5001 * (abs(l.x) + abs(l.y));
        line[i] = l;
    }
    g_v0 = a;
    g_v1 = b;
    g_v2 = c;
    g_axis = axis;
    g_box = vec4(min(p[0], min(p[1], p[2])), max(p[0], max(p[1], p[2])));
#if SSO_VERTEX_COLORS
    g_c0 = v_color[0];
    g_c1 = v_color[1];
    g_c2 = v_color[2];
#endif
#if SSO_TEXTURED
    g_t0 = v_uv[0];
    g_t1 = v_uv[1];
    g_t2 = v_uv[2];
    // Mip level: texels per cell, from the triangle's area in texels over its area in cells.
    vec2 du = (v_uv[1] - v_uv[0]) * u_texture_size, dv = (v_uv[2] - v_uv[0]) * u_texture_size;
    float texels = abs(du.x * dv.y - du.y * dv.x);
    g_lod = 0.5 * log2(max(texels / length(n), 1e-8));
#endif
    float side = max(dims.x, max(dims.y, dims.z));
    for (int i = 0; i < 3; ++i) {
        vec3 q = cross(line[(i + 2) % 3], line[i]);  // vertex i: its two edges' lines meet
        gl_Position = vec4(q.xy / q.z * (2.0 / side) - 1.0, 0.0, 1.0);
        EmitVertex();
    }
    EndPrimitive();
}
