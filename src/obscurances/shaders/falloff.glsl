// The weight of an occluder at distance d from P in the peer estimators (ssao, hbao, sao, gtao
// .frag): SSO_FALLOFF_OWN, the weight `own` that the peer's paper gives; SSO_FALLOFF_TRANSFER,
// the band's transfer, 1 - rho(d / d_max) inside d_max and 0 beyond (transfer.glsl), so that a
// peer estimates the same band as the paper's estimators do.
// The NumPy twin is obscurances.twins.falloff.
#ifndef SSO_FALLOFF_GLSL
#define SSO_FALLOFF_GLSL

float sso_falloff(float d, float own) {
#if SSO_FALLOFF == SSO_FALLOFF_OWN
    return own;
#else
    return d < d_max ? 1.0 - sso_transfer(d / d_max) : 0.0;
#endif
}

#endif
