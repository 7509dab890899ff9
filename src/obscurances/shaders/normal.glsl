// The G-buffer's normal, octahedrally encoded in two fp16 channels (RG16F): the unit sphere
// folded onto the square [-1, 1]^2 through the octahedron |x| + |y| + |z| = 1 (Cigolle, Donow,
// Evangelakos, Mara, McGuire, Meyer, "A Survey of Efficient Representations for Independent
// Unit Vectors", JCGT 3(2), 2014, "oct" with float storage). fp16 keeps the decoded normal
// within about 5e-4 of the written one, as RGBA16F did; the acceptance bias
// (settings.SSOSettings.bias) absorbs it.
// Written by gbuffer.frag, copied by downsample.frag, read by obscurance.frag, filter.frag,
// temporal.frag and combine.frag; view.frag shows it.
// Why: the third component and the unused fourth cost a render target twice the width
// (measured: docs/performance.md, "Measurements behind choices in the code").
// The NumPy twins are obscurances.codecs.encode_normal and codecs.decode_normal.
#ifndef SSO_NORMAL_GLSL
#define SSO_NORMAL_GLSL

vec2 sso_sign_not_zero(vec2 v) {
    return vec2(v.x >= 0.0 ? 1.0 : -1.0, v.y >= 0.0 ? 1.0 : -1.0);
}

vec2 sso_encode_normal(vec3 n) {
    vec2 p = n.xy / (abs(n.x) + abs(n.y) + abs(n.z));
    return n.z >= 0.0 ? p : (1.0 - abs(p.yx)) * sso_sign_not_zero(p);
}

// The unit normal of a covered texel's two channels.
vec3 sso_decode_normal(vec2 e) {
    vec3 v = vec3(e, 1.0 - abs(e.x) - abs(e.y));
    if (v.z < 0.0) v.xy = (1.0 - abs(v.yx)) * sso_sign_not_zero(v.xy);
    return normalize(v);
}

#endif
