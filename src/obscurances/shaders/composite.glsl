// Composite: the lit image of one covered pixel. Included by combine.frag, which draws it as it
// combines the bands: a full-screen pass of its own read the normal, albedo and combined map
// again. Measured on llvmpipe (Crytek Sponza, 800x600, interleaved A/B): combination +
// composite 54.7 -> 52.2 ms on a quiet machine, 83-103 -> 72-83 ms under load; less than the
// old pass's 12-19 ms, since the second render target (RGBA32F) the combination now writes
// costs 6-10 ms itself (docs/algorithm.md, section 6).
// Reads:  the pixel's unit normal, linear albedo and combined obscurance with bleeding; the
//         CompositeConstants block.
// Returns: linear RGB, albedo * (ambient * obscurance_rgb + direct * max(n.l, 0)).
// Follows: the obscurance illumination model (Zhukov, Iones, Kronin 1998; Iones et al. 2003):
// obscurances replace the constant ambient term; the direct light is a plain unshadowed
// directional light. The NumPy twin is obscurances.reference.composite.
#ifndef SSO_COMPOSITE_GLSL
#define SSO_COMPOSITE_GLSL

#include "composite_constants"

vec3 sso_composite(vec3 n, vec3 albedo, vec3 obscurance_rgb) {
    vec3 light = ambient.rgb * obscurance_rgb + direct.rgb * max(dot(n, light_dir.xyz), 0.0);
    return albedo * light;
}

#endif
