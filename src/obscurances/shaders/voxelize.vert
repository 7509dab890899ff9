// Voxelisation, vertex stage: a vertex of the scene into grid units (cells from the grid's
// lowest corner). Reads: in_position (world), optional in_color, in_uv; the VoxelConstants
// block (obscurances.settings). Writes: the vertex in grid units (and its colour, uv) for
// voxelize.geom. The NumPy twin of the three stages is obscurances.twins.voxelize.

#ifndef SSO_VERTEX_COLORS
#define SSO_VERTEX_COLORS 0
#endif
#ifndef SSO_TEXTURED
#define SSO_TEXTURED 0
#endif

#include "voxel_constants"

in vec3 in_position;
out vec3 v_grid;
#if SSO_VERTEX_COLORS
in vec3 in_color;
out vec3 v_color;
#endif
#if SSO_TEXTURED
in vec2 in_uv;
out vec2 v_uv;
#endif

void main() {
    v_grid = (in_position - origin.xyz) / cell_size;
#if SSO_VERTEX_COLORS
    v_color = in_color;
#endif
#if SSO_TEXTURED
    v_uv = in_uv;
#endif
    gl_Position = vec4(0.0, 0.0, 0.0, 1.0);  // placed by voxelize.geom
}
