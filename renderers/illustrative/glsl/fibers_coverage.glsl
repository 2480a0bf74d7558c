// The fiber coverage per block (renderers/illustrative/fibers.py, the 'fiber_near' target): the
// covered fraction of each 2 TAPS x 2 TAPS render-px block of the fiber target (6 x 6 image px),
// which the ink pass samples bilinearly to thin its strokes near fibers (fibers_near.glsl).
// Why blocks, not the fiber target's mipmaps: the mip chain cost 12 ms at 3510x2136 (a pass per
// level over the whole target); one pass over a 1/36-size target reads each covered texel once.
// With linear filtering a tap at a texel corner is the exact mean of its 4 texels, so TAPS^2
// taps give the block's exact mean.
#if defined VERTEX_SHADER

#include "fullscreen.glsl"

void main() {
    fullscreen_triangle();
}

#elif defined FRAGMENT_SHADER

#include "fiber_texel.glsl"
#ifndef TAPS
#define TAPS 3
#endif
uniform sampler2D u_fiber;      // fiber_color / fiber_ink, linear filtering, clamped at the edge
out float f_near;

void main() {
    vec2 size = vec2(textureSize(u_fiber, 0));
    vec2 origin = floor(gl_FragCoord.xy) * float(2 * TAPS);   // the block's first render px
    float sum = 0.0;
    for (int j = 0; j < TAPS; ++j) {
        for (int i = 0; i < TAPS; ++i) {
            sum += fiber_coverage(texture(u_fiber, (origin + vec2(2 * i + 1, 2 * j + 1)) / size));
        }
    }
    f_near = sum / float(TAPS * TAPS);
}

#endif
