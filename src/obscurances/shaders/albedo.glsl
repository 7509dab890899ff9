// The G-buffer's albedo, kept in the w channel of its position texel (RGBA32F), so that one read
// brings an image-space sample all it needs from an occluder: its position and its colour (the
// acceptance test reads only P's own normal, never the occluder's).
// Code: each channel of the linear albedo, clamped to [0, 1], square-root encoded in 8 bits,
//   c = floor(255 sqrt(a) + 0.5), decoded as (c / 255)^2: a gamma-2 curve, close to sRGB's in the
//   darks (the step at albedo a is 2 sqrt(a) / 255: 0.8 % of a at 0.25, 1.8 % at 0.05) and decoded
//   by one multiply. The three bytes as one integer r + 256 g + 65536 b, plus 1, stored as a float:
//   every integer up to 2^24 is exact in fp32, so the code survives any float path (no bit casts
//   that a driver could flush or canonicalise), and w > 0 still marks a surface while the clear's
//   w = 0 marks background.
// Written by gbuffer.frag, copied by downsample.frag, read by obscurance.frag (each accepted
// occluder) and combine.frag (the composite); view.frag shows it.
// Why: with a texture of its own the albedo cost one more read per accepted sample and one more
// render target (measured: docs/performance.md, "Measurements behind choices in the code").
// The NumPy twins are obscurances.codecs.encode_albedo and codecs.decode_albedo.
#ifndef SSO_ALBEDO_GLSL
#define SSO_ALBEDO_GLSL

float sso_encode_albedo(vec3 albedo) {
    uvec3 c = uvec3(floor(sqrt(clamp(albedo, 0.0, 1.0)) * 255.0 + 0.5));
    return float(c.r | (c.g << 8) | (c.b << 16)) + 1.0;
}

// The linear albedo of a covered texel's w (w >= 1).
vec3 sso_decode_albedo(float w) {
    uint code = uint(w) - 1u;
    vec3 c = vec3(uvec3(code, code >> 8, code >> 16) & 255u) / 255.0;
    return c * c;
}

#endif
