// A scene with fibers and no surface: paper, the fiber cores (ink or their colour) and halos
// (paper) from the fiber target; the ink pass does the same for scenes with surfaces.
#if defined VERTEX_SHADER

#include "fullscreen.glsl"

void main() {
    fullscreen_triangle();
}

#elif defined FRAGMENT_SHADER

#include "fiber_texel.glsl"
uniform sampler2D u_fiber;
uniform vec3 u_paper;
out vec4 f_color;

void main() {
    vec4 f = texelFetch(u_fiber, ivec2(gl_FragCoord.xy), 0);
    f_color = vec4(fiber_coverage(f) > 0.5 ? fiber_rgb(f) : u_paper, 1.0);
}

#endif
