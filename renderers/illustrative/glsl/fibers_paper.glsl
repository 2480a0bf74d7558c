// A scene with fibers and no surface: paper, the fiber cores (ink or their colour) and halos
// (paper) from fiber_color; the composition does the same for scenes with surfaces.
#if defined VERTEX_SHADER

#include "fullscreen.glsl"

void main() {
    fullscreen_triangle();
}

#elif defined FRAGMENT_SHADER

uniform sampler2D u_fiber;
uniform vec3 u_paper;
out vec4 f_color;

void main() {
    vec4 f = texelFetch(u_fiber, ivec2(gl_FragCoord.xy), 0);
    f_color = vec4(f.a > 0.75 ? f.rgb : u_paper, 1.0);
}

#endif
