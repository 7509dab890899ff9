// Crytek SSAO: one band by points in a sphere around P compared with the depth buffer.
// Reads:  u_position (xyz camera space, w = the albedo's code, 0 on background), u_normal (unused
//         by the method: it samples a sphere, not a hemisphere), the BandConstants and
//         PeerConstants blocks (obscurances.settings).
// Writes: rgba = accessibility (no colour bleeding: grey), 1 = fully open.
// Follows: Mittring, "Finding Next Gen: CryEngine 2" (SIGGRAPH 2007 course, 8.5.4):
//   sampling   - SSO_SAMPLES points in a sphere of radius d_max x radius_scale around P (the
//                sphere shrunk where its projection exceeds max_radius_px), rotated per pixel
//                about the view axis (sso_pattern; Crytek: a 4x4 random-vector texture);
//   occlusion  - a point is occluded when the depth buffer at its projection lies in front of
//                it by more than `bias` and by less than the sphere's radius (the range check);
//                every occluded point weighs 1: the method has no falloff, and the band's
//                transfer has no place in it (a plane's own half of the sphere is what the x 2
//                below cancels; weighing it by distance would leave planes grey);
//   final      - accessibility 1 - occluded / N, times ssao_scale (a plane hides half of any
//                sphere), clamped to 1 (settings.peers).
// The NumPy twin is obscurances.twins.ssao; keep the two in step.

#include "band_constants"
#include "peer_constants"
#include "pattern.glsl"

layout(rgba32f) readonly uniform image2D u_position;

layout(location = 0) out vec4 out_obscurance;

void main() {
    ivec2 pixel = ivec2(gl_FragCoord.xy);
    vec4 center = imageLoad(u_position, pixel);
    if (center.w == 0.0) {  // background: nothing to light
        out_obscurance = vec4(1.0);
        return;
    }
    vec3 p = center.xyz;
    ivec2 size = imageSize(u_position);
    vec2 middle = vec2(size) * 0.5;  // the principal point, in pixels (a symmetric frustum)
    float reach = min(radius_scale * d_max, max_radius_px * (-p.z) / focal_px);
    vec2 rot = sso_pattern(pixel).xy;

    float occluded = 0.0;
    for (int i = 0; i < SSO_SAMPLES; ++i) {
        vec3 k = sphere[i].xyz;
        vec3 s = p + reach * vec3(rot.x * k.x - rot.y * k.y, rot.y * k.x + rot.x * k.y, k.z);
        float depth = max(-s.z, 1e-6);
        ivec2 q = ivec2(floor(middle + focal_px * s.xy / depth));
        bool inside = all(greaterThanEqual(q, ivec2(0))) && all(lessThan(q, size)) && -s.z > 1e-6;
        vec4 b = imageLoad(u_position, q);  // off screen: an invalid load, unused
        float dz = b.z - s.z;  // > 0: the buffer's surface lies in front of the point
        bool ok = inside && b.w != 0.0 && dz > bias && dz < reach;
        occluded += ok ? 1.0 : 0.0;
    }
    float a = 1.0 - occluded / float(SSO_SAMPLES);
    out_obscurance = vec4(min(1.0, ssao_scale * a));
}
