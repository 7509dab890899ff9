// Voxel pass: the low band's far field traced through a voxel grid of the whole scene
// (voxelize.*), so occluders off screen, behind the camera and behind the first visible surface
// count, times its near field from the screen (docs/algorithm.md, section 3.3).
// Reads:  u_position (xyz camera space, w = the albedo's code, 0 on background), u_normal
//         (octahedral), with SSO_VOXEL_NEAR u_near (the screen estimator's low band with its
//         screen reach cut to the near range: rgb, a as this pass writes), u_counts (R32UI:
//         triangles per cell, occupied where > 0), u_colours (RGBA8: rgb = sqrt albedo), the
//         BandConstants block (binding 0: reach, limit angle, kernel, pattern, bleeding) and the
//         VoxelConstants block (binding 1: camera to world, the grid, where the far field begins).
// Writes: rgb = obscurance with colour bleeding, a = scalar obscurance; 1 = fully open.
// Follows:
//   directions - SSO_SAMPLES per pixel, cosine-weighted: the band's disk kernel (equal-area
//                rings, golden-angle spacing; settings.sample_kernel) turned by the sample
//                pattern (pattern.glsl) and lifted onto the hemisphere around n (Malley's
//                method: a uniform point of the disk, lifted, is cosine-distributed), in the
//                branch-free basis of Duff et al., "Building an Orthonormal Basis, Revisited",
//                JCGT 6(1), 2017. The mean over directions of rho is then W(P) (section 1).
//   march      - from one cell diagonal out along n (the cells of P's own surface lie within a
//                diagonal of P), a 3-D DDA (Amanatides & Woo, Eurographics 1987) through the
//                grid from `far_start` cells along the ray (the far field; nearer, the screen's
//                estimate stands) up to d_max: the first occupied cell gives rho(d / d_max)
//                times its colour (occluder.glsl), d from P to where the ray enters the cell
//                plus half a cell; none gives 1.
//   split      - out = near x far: a direction's light is stopped by whichever of the two
//                ranges holds its first hit, and the two ranges' hits are taken as independent
//                (the bands' product rule, docs/algorithm.md section 5).
// The NumPy twin is obscurances.twins.voxel_obscurance; keep the two in step.

#ifndef SSO_VOXEL_STEPS
#define SSO_VOXEL_STEPS 64
#endif
#ifndef SSO_VOXEL_UNIT
#define SSO_VOXEL_UNIT 3
#endif
#ifndef SSO_VOXEL_NEAR
#define SSO_VOXEL_NEAR 0
#endif

#include "band_constants"
#include "voxel_constants"
#include "transfer.glsl"
#include "pattern.glsl"
#include "normal.glsl"
#include "occluder.glsl"

layout(rgba32f) readonly uniform image2D u_position;
layout(rg16f) readonly uniform image2D u_normal;  // octahedral (normal.glsl)
#if SSO_VOXEL_NEAR
layout(rgba32f) readonly uniform image2D u_near;
#endif
// Images, not samplers: on llvmpipe an imageLoad costs far less than a texelFetch (as the 2-D
// inputs, passes/base.py); their units are fixed here (passes.VOXEL_IMAGE_UNIT and the next,
// after the three 2-D images), since moderngl sets no image3D uniform.
layout(r32ui, binding = SSO_VOXEL_UNIT) readonly uniform uimage3D u_counts;
layout(rgba8, binding = SSO_VOXEL_UNIT + 1) readonly uniform image3D u_colours;

#include "voxel_march.glsl"

layout(location = 0) out vec4 out_obscurance;

void sso_basis(vec3 n, out vec3 t, out vec3 b) {
    float s = n.z >= 0.0 ? 1.0 : -1.0;
    float a = -1.0 / (s + n.z);
    float c = n.x * n.y * a;
    t = vec3(1.0 + s * n.x * n.x * a, s * c, -s * n.x);
    b = vec3(c, s + n.y * n.y * a, -n.y);
}

void main() {
    ivec2 pixel = ivec2(gl_FragCoord.xy);
    vec4 center = imageLoad(u_position, pixel);
    if (center.w == 0.0) {
        out_obscurance = vec4(1.0);  // background
        return;
    }
    vec3 pw = vec3(dot(to_world[0], vec4(center.xyz, 1.0)), dot(to_world[1], vec4(center.xyz, 1.0)),
                   dot(to_world[2], vec4(center.xyz, 1.0)));
    vec3 n = sso_decode_normal(imageLoad(u_normal, pixel).xy);
    vec3 nw = normalize(vec3(dot(to_world[0].xyz, n), dot(to_world[1].xyz, n),
                             dot(to_world[2].xyz, n)));
    vec3 gp = (pw - origin.xyz) / cell_size;
    vec3 g0 = gp + nw * start;
    vec3 tan, bit;
    sso_basis(nw, tan, bit);
    vec3 pattern = sso_pattern(pixel);  // cos, sin of the rotation; radius stratum offset
    float t_max = d_max / cell_size;
    vec4 sum = vec4(0.0);
    for (int i = 0; i < SSO_SAMPLES; ++i) {
        vec2 k = kernel[i].xy;
#if SSO_PATTERN != SSO_PATTERN_TILE
        float t = (float(i) + fract(kernel[i].w + pattern.z)) / float(SSO_SAMPLES);
        k *= sqrt(t / kernel[i].z);
#endif
        float ox = pattern.x * k.x - pattern.y * k.y, oy = pattern.y * k.x + pattern.x * k.y;
        float cz = sqrt(max(0.0, 1.0 - ox * ox - oy * oy));
        vec3 d = tan * ox + bit * oy + nw * cz;
        float th;
        ivec3 c;
        bool hit = sso_march(g0, d, far_start, t_max, th, c) && cz >= cos_limit;
        vec3 sq = imageLoad(u_colours, c).rgb;
        // The distance from P itself (not from the ray's raised start) to where the ray enters
        // the cell, plus half a cell: where in the cell a surface lies is unknown, its middle on
        // average.
        float dist = length(g0 + d * th - gp) + 0.5;
        float rho = sso_transfer(hit ? min(dist / t_max, 1.0) : 0.0);
        sum += hit ? vec4(rho * sso_occluder_colour(sq * sq), rho) : vec4(1.0);
    }
    out_obscurance = sum / float(SSO_SAMPLES);
#if SSO_VOXEL_NEAR
    out_obscurance *= imageLoad(u_near, pixel);
#endif
}
