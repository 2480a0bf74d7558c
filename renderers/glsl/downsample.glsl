// Box down-sampling for supersampling: output pixel (x, y) is the plain mean of the
// FACTOR x FACTOR render pixels it covers (exact integer footprint, no bilinear taps).
// FACTOR is compiled in, not a uniform: constant loop bounds unroll (on llvmpipe a 1:1 copy
// at 880x720 measured ~14 ms with a uniform-bounded loop against a few ms unrolled).
// MONO 1: the source has one channel (the 'ink' target: a gray picture, r = g = b), so
// rgb = r and alpha = 1; the pass then also runs at factor 1, as a 1:1 copy into RGB
// (renderers.frame.resolved), so what comes after it sees the same image either way.
#ifndef FACTOR
#define FACTOR 2
#endif
#ifndef MONO
#define MONO 0
#endif
#if defined VERTEX_SHADER

#include "fullscreen.glsl"

void main() {
    fullscreen_triangle();
}

#elif defined FRAGMENT_SHADER

uniform sampler2D u_color;
out vec4 f_color;

void main() {
    ivec2 base = ivec2(gl_FragCoord.xy) * FACTOR;
#if FACTOR == 1
    f_color = texelFetch(u_color, base, 0);
#else
    vec4 sum = vec4(0.0);
    for (int j = 0; j < FACTOR; ++j) {
        for (int i = 0; i < FACTOR; ++i) {
            sum += texelFetch(u_color, base + ivec2(i, j), 0);
        }
    }
    f_color = sum / float(FACTOR * FACTOR);
#endif
#if MONO
    f_color = vec4(f_color.rrr, 1.0);
#endif
}

#endif
