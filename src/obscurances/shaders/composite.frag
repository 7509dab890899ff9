// Composite pass: the lit image.
// Reads:  u_position (w = coverage), u_normal, u_albedo, u_obscurance (rgb with bleeding),
//         the CompositeConstants block.
// Writes: linear RGB: albedo * (ambient * obscurance_rgb + direct * max(n.l, 0)), or the
//         background colour where no surface is.
// Follows: the obscurance illumination model (Zhukov, Iones, Kronin 1998; Iones et al. 2003):
// obscurances replace the constant ambient term; the direct light is a plain unshadowed
// directional light. The NumPy twin is obscurances.reference.composite.

#include "composite_constants"

uniform sampler2D u_position;
uniform sampler2D u_normal;
uniform sampler2D u_albedo;
uniform sampler2D u_obscurance;

layout(location = 0) out vec4 out_color;

void main() {
    ivec2 pixel = ivec2(gl_FragCoord.xy);
    if (texelFetch(u_position, pixel, 0).w == 0.0) {
        out_color = background;
        return;
    }
    vec3 n = texelFetch(u_normal, pixel, 0).xyz;
    vec3 albedo = texelFetch(u_albedo, pixel, 0).rgb;
    vec3 o = texelFetch(u_obscurance, pixel, 0).rgb;
    vec3 light = ambient.rgb * o + direct.rgb * max(dot(n, light_dir.xyz), 0.0);
    out_color = vec4(albedo * light, 1.0);
}
