// Fiber coverage around a fragment (thesis 5.2), for the ink pass (hatching.glsl): strokes thin
// out and vanish near fibers (FIBERS 1), or turn gray (FIBERS 2).
//
// The thesis counts the covered pixels in a 5x5 window; here the count is 25 x the covered
// fraction read as ONE bilinear fetch of 'fiber_near' (the coverage of 6x6 image-px blocks,
// fibers_coverage.glsl): a window of box(6) * tent(6) px, smooth, reaching ~6 px, where 25
// fetches cost the pass 9 ms of 33 at 880x720 on llvmpipe. 6 px: the smallest block that keeps
// "no stroke within the halo + 2 px" (tests/test_fiber_render.py) with the default vanish count.
#include "fiber_texel.glsl"
uniform sampler2D u_fiber;      // fiber_color / fiber_ink (fiber_texel.glsl): the pixel's own fiber
uniform sampler2D u_fiber_near; // covered fraction per block, linear filtering
uniform vec2 u_fiber_near_scale;// render px -> u_fiber_near's texture coordinates
uniform float u_fiber_vanish;   // this many covered pixels (of 25) leave no stroke
uniform float u_fiber_gray;     // gray mode: the gray of the context's ink at that count

float fiber_near_count(ivec2 p) {
    return 25.0 * texture(u_fiber_near, (vec2(p) + 0.5) * u_fiber_near_scale).r;
}

// The stroke radius w, thinned by the fibers around: w at no fiber, 0 (no stroke) at u_fiber_vanish.
int fiber_thinned_width(ivec2 p, int w) {
    float keep = clamp(1.0 - fiber_near_count(p) / u_fiber_vanish, 0.0, 1.0);
    return int(round(float(w) * keep));
}
