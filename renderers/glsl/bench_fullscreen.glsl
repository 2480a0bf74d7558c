// Floors for `touchframe bench render`: what a full-screen pass costs before it does anything.
// FETCHES = 0: the trivial pass (one constant colour per fragment, the cost of rasterising and
// writing the target). FETCHES = 16: sixteen texelFetch of an RGBA32F texture per fragment at
// the offsets of a 16-sample screen-space kernel (within 8 px), what an SSAO pass reads.
#if defined VERTEX_SHADER

#include "fullscreen.glsl"

void main() {
    fullscreen_triangle();
}

#elif defined FRAGMENT_SHADER

out vec4 f_color;

#if FETCHES > 0
uniform sampler2D u_source;

const ivec2 KERNEL[16] = ivec2[16](
    ivec2(1, 0), ivec2(0, 2), ivec2(-3, 1), ivec2(-1, -3), ivec2(4, -2), ivec2(2, 4), ivec2(-5, 3),
    ivec2(-4, -4), ivec2(6, 1), ivec2(1, 6), ivec2(-7, -1), ivec2(-2, -7), ivec2(7, 5), ivec2(-5, 7),
    ivec2(-8, -5), ivec2(5, -8));
#endif

void main() {
#if FETCHES > 0
    ivec2 size = textureSize(u_source, 0) - 1;
    ivec2 here = ivec2(gl_FragCoord.xy);
    vec4 sum = vec4(0.0);
    for (int i = 0; i < FETCHES; ++i) {
        sum += texelFetch(u_source, clamp(here + KERNEL[i], ivec2(0), size), 0);
    }
    f_color = vec4(sum.rgb / float(FETCHES), 1.0);
#else
    f_color = vec4(0.5, 0.5, 0.5, 1.0);
#endif
}

#endif
