// Fiber coverage around a fragment (thesis 5.2), for the ink pass (hatching.glsl): strokes thin
// out and vanish near fibers (FIBERS 1), or turn gray (FIBERS 2).
//
// The count of covered pixels in a 5x5 window (one image px apart) is read as ONE trilinear
// fetch of the fiber target's mipmaps (built by the fiber pass, renderers/illustrative/fibers.py):
// 25 x the mean coverage over a window of the same spread (a level-L texel is a 2^L box, the
// bilinear tent doubles it: variance 4^L / 4 = that of the 5-px box, 25 s^2 / 12, at
// L = log2(2.89 s), s = the supersampling), where 25 fetches cost the pass 9 ms of 33 at
// 880x720 on llvmpipe.
#include "fiber_texel.glsl"
uniform sampler2D u_fiber;      // fiber_color / fiber_ink (fiber_texel.glsl), mipmapped
uniform float u_fiber_lod;      // L above
uniform float u_fiber_vanish;   // this many covered pixels (of 25) leave no stroke
uniform float u_fiber_gray;     // gray mode: the gray of the context's ink at that count

float fiber_near_count(ivec2 p) {
    vec2 uv = (vec2(p) + 0.5) / vec2(textureSize(u_fiber, 0));
    return 25.0 * fiber_coverage(textureLod(u_fiber, uv, u_fiber_lod));
}

// The stroke radius w, thinned by the fibers around: w at no fiber, 0 (no stroke) at u_fiber_vanish.
int fiber_thinned_width(ivec2 p, int w) {
    float keep = clamp(1.0 - fiber_near_count(p) / u_fiber_vanish, 0.0, 1.0);
    return int(round(float(w) * keep));
}
