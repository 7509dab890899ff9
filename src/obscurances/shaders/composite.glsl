// Composite: the lit image of one covered pixel. Included by combine.frag, which draws it as it
// combines the bands: a full-screen pass of its own read the normal, albedo and combined map
// again (docs/algorithm.md, section 6; measured: docs/performance.md, "Measurements behind
// choices in the code").
// Reads:  the pixel's unit normal, linear albedo and combined obscurance with bleeding; the
//         CompositeConstants block.
// Returns: linear RGB, albedo * (ambient * obscurance_rgb + direct * max(n.l, 0)).
// Follows: the obscurance illumination model (Zhukov, Iones, Kronin 1998; Iones et al. 2003):
// obscurances replace the constant ambient term; the direct light is a plain unshadowed
// directional light. The NumPy twin is obscurances.twins.composite.
#ifndef SSO_COMPOSITE_GLSL
#define SSO_COMPOSITE_GLSL

#include "composite_constants"

vec3 sso_composite(vec3 n, vec3 albedo, vec3 obscurance_rgb) {
    vec3 light = ambient.rgb * obscurance_rgb + direct.rgb * max(dot(n, light_dir.xyz), 0.0);
    return albedo * light;
}

#endif
