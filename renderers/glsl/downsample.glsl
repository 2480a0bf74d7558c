// Box down-sampling for supersampling: output pixel (x, y) is the plain mean of the
// FACTOR x FACTOR render pixels it covers (exact integer footprint, no bilinear taps).
#if defined VERTEX_SHADER

#include "fullscreen.glsl"

void main() {
    fullscreen_triangle();
}

#elif defined FRAGMENT_SHADER

uniform sampler2D u_color;
uniform int u_factor;
out vec4 f_color;

void main() {
    ivec2 base = ivec2(gl_FragCoord.xy) * u_factor;
    vec4 sum = vec4(0.0);
    for (int j = 0; j < u_factor; ++j) {
        for (int i = 0; i < u_factor; ++i) {
            sum += texelFetch(u_color, base + ivec2(i, j), 0);
        }
    }
    f_color = sum / float(u_factor * u_factor);
}

#endif
