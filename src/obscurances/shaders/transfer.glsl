// Obscurance transfer functions rho(x), x = d / d_max in [0, 1). rho = 1 beyond d_max.
// Forms from the Girona group's obscurance code (starviewer ObscuranceThread::obscurance);
// the enum values come from obscurances.settings.Transfer as SSO_TRANSFER_* defines.
#ifndef SSO_TRANSFER_GLSL
#define SSO_TRANSFER_GLSL

float sso_transfer(float x) {
#if SSO_TRANSFER == SSO_TRANSFER_SQRT
    return sqrt(x);
#elif SSO_TRANSFER == SSO_TRANSFER_LINEAR
    return x;
#elif SSO_TRANSFER == SSO_TRANSFER_EXP
    // (1 - e^-x) / (1 - e^-1): normalised so that rho reaches 1 at d_max.
    return (1.0 - exp(-x)) / (1.0 - exp(-1.0));
#else
    return 0.0;  // SSO_TRANSFER_AO: any occluder inside d_max blocks fully.
#endif
}

#endif
