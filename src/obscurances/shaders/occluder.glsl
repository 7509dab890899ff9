// The colour an occluder passes on, shared by both band passes (obscurance.frag, horizon.frag).
// Reads:  BandConstants.albedo_scale (1 / the scene's mean albedo, or 1), BandConstants.bleeding.
// Colour-bleeding obscurances (Mendez, Sbert, Cata 2003): the occluder's diffuse colour stands
// for the light it reflects; scaled down to at most 1 per channel (hue kept), so an occluder
// never sends more light than an open direction, and mixed toward white by 1 - bleeding.
// The NumPy twin is obscurances.twins.occluder_colour.
#ifndef SSO_OCCLUDER_GLSL
#define SSO_OCCLUDER_GLSL

vec3 sso_occluder_colour(vec3 albedo) {
    vec3 c = albedo * albedo_scale.rgb;
    c /= max(1.0, max(c.r, max(c.g, c.b)));
    return mix(vec3(1.0), c, bleeding);
}

#endif
