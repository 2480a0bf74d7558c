// What the fiber pass stores per pixel, and how the ink passes read it back.
// FIBER_RG 0: fiber_color (RGBA8): rgb = the pixel's final colour (the core's ink or set
//   colour, the halo's paper), a = coverage (1 core or halo, 0 none).
// FIBER_RG 1: fiber_ink (RG8), for monochrome scenes: r = that colour's gray, g = coverage;
//   half the bytes (renderers/illustrative/fibers.py fiber_target).
// Coverage is 0 or 1 per pixel, so a mean of it is the covered fraction (fibers_coverage.glsl).
#ifndef FIBER_RG
#define FIBER_RG 0
#endif

vec4 fiber_texel(vec3 colour) {
#if FIBER_RG
    return vec4(colour.r, 1.0, 0.0, 1.0);
#else
    return vec4(colour, 1.0);
#endif
}

float fiber_coverage(vec4 t) {
#if FIBER_RG
    return t.g;
#else
    return t.a;
#endif
}

vec3 fiber_rgb(vec4 t) {
#if FIBER_RG
    return vec3(t.r);
#else
    return t.rgb;
#endif
}
