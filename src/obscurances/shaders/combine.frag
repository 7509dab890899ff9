// Combination pass: the three band maps into the final obscurance map.
// Reads:  u_low, u_mid, u_high (rgb = obscurance with bleeding, a = scalar; 1 = open),
//         the CombineConstants block (per-band weights, 0 = band disabled).
// Writes: rgb = combined obscurance with bleeding, a = combined scalar obscurance.
// Follows: Sunyer et al. 2010, section 1 ("the final map combines the three layers"); the paper
// does not say how, so SSO_COMBINE selects product, minimum or weighted mean (docs/algorithm.md).
// The NumPy twin is obscurances.reference.combine.

#include "combine_constants"

uniform sampler2D u_low;
uniform sampler2D u_mid;
uniform sampler2D u_high;

layout(location = 0) out vec4 out_obscurance;

void main() {
    ivec2 pixel = ivec2(gl_FragCoord.xy);
    vec4 b[3] = vec4[3](texelFetch(u_low, pixel, 0), texelFetch(u_mid, pixel, 0),
                        texelFetch(u_high, pixel, 0));
#if SSO_COMBINE == SSO_COMBINE_PRODUCT
    vec4 o = vec4(1.0);
    for (int i = 0; i < 3; ++i) if (weights[i] > 0.0) o *= b[i];
#elif SSO_COMBINE == SSO_COMBINE_MIN
    vec4 o = vec4(1.0);
    for (int i = 0; i < 3; ++i) if (weights[i] > 0.0) o = min(o, b[i]);
#else
    vec4 o = vec4(0.0);
    float w = 0.0;
    for (int i = 0; i < 3; ++i) { o += weights[i] * b[i]; w += weights[i]; }
    o = w > 0.0 ? o / w : vec4(1.0);
#endif
    out_obscurance = o;
}
