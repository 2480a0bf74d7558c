// Fiber coverage around a fragment (thesis 5.2): how many of the 5x5 window's samples, u_fiber_step
// render px apart (one image px), are covered by a fiber (core or halo). Included by the hatching
// (strokes thin out and vanish) and the composition (gray mode) inside their #if FIBERS blocks.
uniform sampler2D u_fiber;      // fiber_color: a = 1 core, 0.5 halo, 0 none
uniform int u_fiber_step;
uniform float u_fiber_vanish;   // this many covered samples (of 25) leave no stroke
uniform float u_fiber_gray;     // gray mode: the gray of the context's ink at that count

int fiber_near_count(ivec2 p) {
    ivec2 size = textureSize(u_fiber, 0);
    int count = 0;
    for (int j = -2; j <= 2; ++j) {
        for (int i = -2; i <= 2; ++i) {
            ivec2 q = clamp(p + ivec2(i, j) * u_fiber_step, ivec2(0), size - 1);
            count += int(texelFetch(u_fiber, q, 0).a > 0.25);
        }
    }
    return count;
}

// The stroke radius w, thinned by the fibers around: w at no fiber, 0 (no stroke) at u_fiber_vanish.
int fiber_thinned_width(ivec2 p, int w) {
    float keep = clamp(1.0 - float(fiber_near_count(p)) / u_fiber_vanish, 0.0, 1.0);
    return int(round(float(w) * keep));
}
