// The 3-D DDA through the voxel grid (Amanatides & Woo, "A Fast Voxel Traversal Algorithm for
// Ray Tracing", Eurographics 1987), shared by voxel_obscurance.frag (the low band's rays) and
// view.frag (the grid view mode). The including shader declares u_counts (r32ui uimage3D:
// occupied where > 0), the VoxelConstants block (dims) and SSO_VOXEL_STEPS (the loop bound).
// The NumPy twin is obscurances.twins.voxel_obscurance._march.

// The first occupied cell from g0 along d (grid units) between t_min and t_max: true and its t
// and cell.
bool sso_march(vec3 g0, vec3 d, float t_min, float t_max, out float t, out ivec3 cell) {
    d = mix(d, vec3(1e-12), lessThan(abs(d), vec3(1e-12)));
    vec3 inv = 1.0 / d;
    vec3 ta = -g0 * inv, tb = (dims.xyz - g0) * inv;
    vec3 near = min(ta, tb), far = max(ta, tb);
    float t0 = max(max(near.x, max(near.y, near.z)), t_min);
    float t1 = min(min(far.x, min(far.y, far.z)), t_max);
    t = t0;
    ivec3 size = ivec3(dims.xyz);
    cell = clamp(ivec3(floor(g0 + d * t0)), ivec3(0), size - 1);
    if (t0 >= t1) {
        return false;
    }
    bvec3 positive = greaterThan(d, vec3(0.0));
    vec3 t_next = (vec3(cell) + vec3(positive) - g0) * inv;
    vec3 t_delta = abs(inv);
    ivec3 step = mix(ivec3(-1), ivec3(1), positive);
    for (int i = 0; i < SSO_VOXEL_STEPS; ++i) {
        if (imageLoad(u_counts, cell).r > 0u) {
            return true;
        }
        int ax = (t_next.x <= t_next.y && t_next.x <= t_next.z) ? 0
                 : (t_next.y <= t_next.z ? 1 : 2);
        t = t_next[ax];
        cell[ax] += step[ax];
        t_next[ax] += t_delta[ax];
        if (cell[ax] < 0 || cell[ax] >= size[ax] || t >= t1) {
            return false;
        }
    }
    return false;
}
