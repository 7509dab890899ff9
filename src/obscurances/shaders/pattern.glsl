// Per-pixel sample pattern of the obscurance pass: the rotation of the sample kernel and the
// offset of its radius strata. Included by obscurance.frag after the BandConstants block.
// Reads:  BandConstants.rotation (tile), BandConstants.pattern_key (hash, ign); SSO_PATTERN and
//         the hash constants, #defines from obscurances.settings.pattern_defines (the only copy).
// Returns: vec3(cos, sin, t) - the rotation, and t in [0, 1), added modulo 1 to every sample's
//         jitter within its equal-area ring (a Cranley-Patterson rotation; obscurance.frag).
// Follows: SSO_PATTERN_TILE - the paper (Sunyer et al. 2010) reads its random numbers from a
//           texture; a 4x4 tile of stratified rotations is the interleaved sampling of Crytek SSAO
//           and HBAO. No radius offset. Its period shows as a 4-pixel grid unless filtered.
//          SSO_PATTERN_HASH - PCG2D (Jarzynski & Olano, JCGT 9(3) 2020) of the pixel shifted by
//           pattern_key: white noise, no period, no texture and no table.
//          SSO_PATTERN_IGN - interleaved gradient noise (Jimenez, SIGGRAPH 2014): a gradient that
//           gives every 3x3 neighbourhood well-spread values, in 0.32 fixed point so that the GPU
//           and the NumPy twin agree bit for bit (see settings.IGN_X).
// Angles and offsets take the top 24 bits of a 32-bit value: exact in a float, on both sides.
// The NumPy twin is obscurances.twins.pattern.
#ifndef SSO_PATTERN_GLSL
#define SSO_PATTERN_GLSL

uvec2 sso_pcg2d(uvec2 v) {
    v = v * SSO_PCG_MULTIPLIER + SSO_PCG_INCREMENT;
    v.x += v.y * SSO_PCG_MULTIPLIER;
    v.y += v.x * SSO_PCG_MULTIPLIER;
    v ^= v >> 16u;
    v.x += v.y * SSO_PCG_MULTIPLIER;
    v.y += v.x * SSO_PCG_MULTIPLIER;
    v ^= v >> 16u;
    return v;
}

// fract(scale * fract(a.x * x + a.y * y)) with every fraction as a uint over 2^32: the inner
// fract is the wrap of uint arithmetic, and scale * f = whole * f + fraction * f, whose second
// term is the high word of a 32 x 32-bit product.
uint sso_ign(uvec2 v) {
    uint f = SSO_IGN_X * v.x + SSO_IGN_Y * v.y;
    uint high, low;
    umulExtended(SSO_IGN_FRACTION, f, high, low);
    return SSO_IGN_WHOLE * f + high;
}

float sso_unit(uint bits) {  // [0, 1) from the top 24 bits: exact in fp32
    return float(bits >> 8u) * (1.0 / 16777216.0);
}

vec3 sso_pattern(ivec2 pixel) {
#if SSO_PATTERN == SSO_PATTERN_TILE
    return vec3(rotation[(pixel.x % SSO_TILE) + SSO_TILE * (pixel.y % SSO_TILE)].xy, 0.0);
#else
    uvec2 v = uvec2(pixel) + pattern_key;
#if SSO_PATTERN == SSO_PATTERN_HASH
    // PCG2D's first word is mixed one step less than its second, and its top bits keep a lattice
    // (an autocorrelation of 0.27 at lag (62, -1), tests/test_pattern.py): the angle takes the
    // second word, the offset the two words' xor.
    uvec2 r = sso_pcg2d(v);
    uvec2 h = uvec2(r.y, r.x ^ r.y);
#else
    // Offsets from the transposed gradient: its own direction, uncorrelated with the angle's.
    uvec2 h = uvec2(sso_ign(v), sso_ign(v.yx));
#endif
    float angle = 6.2831855 * sso_unit(h.x);
    return vec3(cos(angle), sin(angle), sso_unit(h.y));
#endif
}

#endif
