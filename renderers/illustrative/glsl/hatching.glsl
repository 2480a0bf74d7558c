// The ink pass: screen-space hatching, silhouettes and the composition in ONE full-screen pass
// into the output (paper, ink, fibers, slices).
//
// Why one pass: on a CPU rasteriser (llvmpipe) a full-screen pass costs its setup plus what
// every fragment executes, and a branch does not skip work (both sides of an `if` run under a
// lane mask, loops at least once: measured, renderers/illustrative/renderer.py). So the strokes,
// the silhouettes and the composition share one walk over the G-buffer, and every optional part
// (fibers, slices, curved distance functions) is compiled in by a #define only for the scenes
// that have it, not switched at run time. The dots of 'stipple' surfaces come from the SSAO
// pass, which has the AO that sets their density at hand (ssao.glsl, stipple_surface.glsl).
//
// Strokes: a fragment is on a stroke when the distance index D(p) = d(p) / spacing crosses an
// integer between it and a neighbour within the stroke radius w (same object, no depth jump);
// only the lower side is inked, so a stroke is w pixels wide across (times |gx|+|gy| / |g|,
// 1..1.41 with its direction) whatever the surface's angle: a steep surface packs strokes
// closer, never wider. The plane-crossing test over the square of radius w needs only its ring
// of 8: a (locally linear) index is largest on the square at a corner, so "some pixel within w
// is past the next plane" is "some ring pixel is". The ring is fetched once, e = u_edge_px
// away (the silhouettes' distance, 1 image px), and the index at radius w is extrapolated
// along each ring direction, D(p) + (w / e) (D(q) - D(p)): exact at w = e (the usual case)
// and for a plane seen in parallel projection, so an AO-widened or fiber-thinned stroke costs no
// extra fetches.
// Diagonals: the index is locally linear (the corner argument above), so a diagonal
// neighbour's index is D(x) + D(y) - D(p) from the two axis neighbours beside it (counted
// when both lie on this surface), and the largest over the ring is max(max of the axis ones,
// max_x + max_y - D(p)): 4 fetches, not 8, and no per-diagonal work (on the sample at
// 880x720, 2.5 % of the ink pixels differ from fetched diagonals, 0.09 % of all pixels).
// w follows AO: u_width where open, + ceil(u_wide (1 - AO / u_wide_below))
// where darker; around fibers it thins out and vanishes (FIBERS 1, fibers_near.glsl).
//
// Distance functions (DISTANCE, HatchStyle.distance), c = position - scene centre, n a layer's
// unit direction, L = u_bend_mm; all have |grad d| = 1 at c = 0 and are steady (C1) elsewhere:
//   0 plane     d = n.c
//   1 bent      d = n.c + |c - (n.c) n|^2 / 2L     planes bent into paraboloids about the centre
//   2 cylinder  d = |P(c + L n)| - L                cylinders about axis a (P removes a), behind
//   3 sphere    d = |c + L n| - L                   spheres about a point L behind the centre
// DISTANCE 0 needs no world position: with the view position v = depth (ray, -1) of a pixel,
//   D = (R n / spacing) . v + fract(n . (eye - centre) / spacing + offset)
// (R the view rotation; the bracket in float64 on the CPU: renderers/illustrative/styles.py
// layer_uniforms), one 3x3 product per neighbour for all three layers.
//
// Composition, front to back (the thesis's order): a fiber's core (ink or its colour) and halo
// (paper) cover everything; then the slices' iso-lines and stipples; then the surface's strokes
// and silhouettes; else paper.
#if defined VERTEX_SHADER

#include "fullscreen.glsl"

void main() {
    fullscreen_triangle();
}

#elif defined FRAGMENT_SHADER

#ifndef DISTANCE
#define DISTANCE 0
#endif
#ifndef HATCHED
#define HATCHED 1       // 0: no surface is hatched: silhouettes only, no AO
#endif
#ifndef STIPPLED
#define STIPPLED 0      // some surface has the 'stipple' style (its dots come in the ao target)
#endif
#define SSAO_DOT (254.5 / 255.0)   // ao above this: a stipple dot (ssao.glsl)
#ifndef FIBERS
#define FIBERS 0        // renderers/illustrative/fibers.py CONTEXT_MODES: 1 thin, 2 gray, 3 none
#endif
#ifndef SLICES
#define SLICES 0        // renderers/illustrative/slices.py: 1 slices, 2 slices + stipples
#endif
#include "gbuffer_pack.glsl"
#include "gbuffer_world.glsl"
#ifndef MAX_OBJECTS
#error MAX_OBJECTS comes from Python (renderers/illustrative/styles.py), passed as a #define
#endif
#define LAYERS 3
uniform usampler2D u_gbuffer;   // depth + packed view normal + object id (gbuffer_pack.glsl)
uniform vec3 u_paper;
uniform int u_edge_px;          // ring / silhouette neighbour distance e (render px)
uniform float u_depth_jump;     // relative depth step that separates surfaces
uniform float u_crease_cos;     // normals turning more than this (cos) make a line
out vec4 f_color;

#if HATCHED
uniform sampler2D u_ao;
// per object id: x = style (0 none/contour, 1 parallel, 2 cross, 3 stipple), y = layer 2 where
// AO is darker than this, z = layer 3 where darker than this. One vec4 array, not three: an int
// array indexed per fragment cost the pass 8 ms of 39 on llvmpipe (880x720).
uniform vec4 u_object[MAX_OBJECTS];
uniform int u_width;            // stroke radius where AO = 1 (render px)
uniform int u_wide;             // extra radius at AO = 0
uniform float u_wide_below;     // strokes widen where AO is below this
#if DISTANCE == 0
uniform vec4 u_layer[MAX_OBJECTS * LAYERS];   // per object, layer: xyz = R n / spacing, w = the bracket
#else
uniform vec3 u_plane[MAX_OBJECTS * LAYERS];   // per object id, per layer: unit direction (world)
uniform vec3 u_axis[MAX_OBJECTS * LAYERS];    // per layer: cylinder axis (DISTANCE 2)
uniform float u_offset[MAX_OBJECTS * LAYERS]; // 0 (curved distances keep the centre's index)
uniform float u_bend_mm;        // L above
#endif
#if DISTANCE != 0
uniform float u_inv_spacing[MAX_OBJECTS];     // 1 / plane spacing (mm), per object
uniform vec3 u_centre;          // scene centre minus the G-buffer origin (mm)
#endif
#endif

#if FIBERS
#include "fibers_near.glsl"
#endif
#if SLICES
uniform sampler2D u_slice;      // r: the slice's iso-line (1 = ink)
#if SLICES > 1
uniform sampler2D u_stipple;    // gray-matter dots (1 = ink)
#endif
#endif

// Silhouette between this fragment and a neighbour (depth there, octahedral normal xyz and id w
// of the normal word; nh2 = |nh|^2): an object boundary is inked on the nearer side only
// (background is infinitely far); within an object a depth step or a crease. The normals come
// as gb_octahedron gives them, not normalised: cos(a, b) < c is dot |dot| < c |c| |a|^2 |b|^2,
// with no square root. Written without early returns or && / ||: on a CPU rasteriser a branch
// runs both sides under a mask anyway, and selects are cheaper than the mask bookkeeping.
bool edge(float here, vec4 nh, float nh2, float there, vec4 nt) {
    float c = dot(nh.xyz, nt.xyz);
    bool boundary = any(bvec2(there <= 0.0, there > here));
    bool inside = any(bvec2(there - here > u_depth_jump * here,
                            c * abs(c) < u_crease_cos * abs(u_crease_cos) * nh2 * dot(nt.xyz, nt.xyz)));
    return nt.w != nh.w ? boundary : inside;
}

#if HATCHED
// The layers of one object, gathered from the uniform arrays once per fragment (not per
// neighbour: an array indexed by the fragment's object id is a per-lane gather on a CPU).
struct Layers {
#if DISTANCE == 0
    mat3 m;         // columns: R n_k / spacing
    vec3 w;
#else
    vec3 n[LAYERS];
    vec3 axis[LAYERS];
    vec3 offset;
    float inv_spacing;
#endif
};

Layers layers_of(int object) {
    Layers l;
#if DISTANCE == 0
    vec4 a = u_layer[object * LAYERS], b = u_layer[object * LAYERS + 1], c = u_layer[object * LAYERS + 2];
    l.m = mat3(a.xyz, b.xyz, c.xyz);
    l.w = vec3(a.w, b.w, c.w);
#else
    for (int k = 0; k < LAYERS; ++k) {
        l.n[k] = u_plane[object * LAYERS + k];
        l.axis[k] = u_axis[object * LAYERS + k];
        l.offset[k] = u_offset[object * LAYERS + k];
    }
    l.inv_spacing = u_inv_spacing[object];
#endif
    return l;
}

#if DISTANCE != 0
float distance_mm(vec3 c, vec3 n, vec3 ax) {
#if DISTANCE == 1
    float a = dot(c, n);
    vec3 t = c - a * n;
    return a + dot(t, t) / (2.0 * u_bend_mm);
#elif DISTANCE == 2
    vec3 e = c + u_bend_mm * n;
    return length(e - dot(e, ax) * ax) - u_bend_mm;
#else
    return length(c + u_bend_mm * n) - u_bend_mm;
#endif
}
#endif

// The three layers' distance indices D_k of pixel q at view depth d.
vec3 index3(float d, ivec2 q, Layers l) {
#if DISTANCE == 0
    return gb_view(d, q) * l.m + l.w;   // row vector: (L_k . v)_k
#else
    vec3 c = gb_world(d, q).xyz - u_centre;
    return vec3(distance_mm(c, l.n[0], l.axis[0]), distance_mm(c, l.n[1], l.axis[1]),
                distance_mm(c, l.n[2], l.axis[2])) * l.inv_spacing + l.offset;
#endif
}

// The ring's indices, set up once per fragment. DISTANCE 0: D(q) = d_q (A + sx Bx + sy By) + w
// for the neighbour at (sx, sy) e px with view depth d_q (the ray is linear in the pixel);
// otherwise the world position of each neighbour (index3).
struct Ring {
    vec3 d;         // D(p)
#if DISTANCE == 0
    vec3 a, bx, by, w;
#else
    ivec2 p;
    Layers l;
#endif
};

Ring ring_of(float here, ivec2 p, Layers l) {
    Ring g;
    g.d = index3(here, p, l);
#if DISTANCE == 0
    g.a = gb_view(1.0, p) * l.m;
    float e = float(u_edge_px);
    g.bx = e * u_gb_ray.x * vec3(l.m[0].x, l.m[1].x, l.m[2].x);
    g.by = e * u_gb_ray.y * vec3(l.m[0].y, l.m[1].y, l.m[2].y);
    g.w = l.w;
#else
    g.p = p;
    g.l = l;
#endif
    return g;
}

// D(q) of the neighbour at (sx, sy) * u_edge_px with view depth there.
vec3 ring_index(Ring g, float there, vec2 s) {
#if DISTANCE == 0
    return there * (g.a + s.x * g.bx + s.y * g.by) + g.w;
#else
    return index3(there, g.p + ivec2(s) * u_edge_px, g.l);
#endif
}
#endif

const ivec2 AXES[4] = ivec2[4](ivec2(1, 0), ivec2(-1, 0), ivec2(0, 1), ivec2(0, -1));

void main() {
    ivec2 p = ivec2(gl_FragCoord.xy);
    ivec2 size = textureSize(u_gbuffer, 0);
    uvec2 texel = texelFetch(u_gbuffer, p, 0).xy;
    float here = gb_depth(texel);
    vec4 nh = gb_octahedron(texel.y);
    float nh2 = dot(nh.xyz, nh.xyz);
    bool ink = false;
#if HATCHED
    int object = clamp(int(nh.w + 0.5), 0, MAX_OBJECTS - 1);
    vec4 look = u_object[object];
    int style = int(look.x);
    float ao = texelFetch(u_ao, p, 0).r;
    int w = style > 0 ? u_width + int(ceil(float(u_wide) * clamp(1.0 - ao / u_wide_below, 0.0, 1.0))) : 0;
#if FIBERS == 1
    w = fiber_thinned_width(p, w);  // strokes thin out and vanish around fibers (fibers_near.glsl)
#endif
    int layers = style == 1 ? 1 : style == 2 ? 1 + int(ao < look.y) + int(ao < look.z) : 0;
    Layers l = layers_of(object);
    Ring ring = ring_of(here, p, l);
    // the next integer per layer; a layer this fragment does not draw can never be reached
    vec3 next = mix(vec3(3.0e38), floor(ring.d) + 1.0, lessThan(vec3(0.0, 1.0, 2.0), vec3(float(layers))));
    // a neighbour q is past the next plane at radius w when d + (w / e) (D(q) - d) >= next
    float reach = float(w) / float(u_edge_px);
    vec3 past = reach > 0.0 ? ring.d + (next - ring.d) / reach : vec3(3.0e38);
#if STIPPLED
    ink = ao > SSAO_DOT;    // a stipple dot of a 'stipple' surface, found by the SSAO pass (ssao.glsl)
#endif
#endif
    // the ring: the 4 axis neighbours are fetched (silhouettes and strokes); the 4 diagonal ones
    // are predicted from them (strokes; see "Diagonals" above)
#if HATCHED
    vec3 lo = vec3(-3.0e38);
    vec3 mx = lo, my = lo;  // the larger index of the two x (y) neighbours on this surface
#endif
    for (int r = 0; r < 4; ++r) {
        ivec2 q = clamp(p + AXES[r] * u_edge_px, ivec2(0), size - 1);
        uvec2 t = texelFetch(u_gbuffer, q, 0).xy;
        float there = gb_depth(t);
        vec4 nt = gb_octahedron(t.y);
        ink = any(bvec2(ink, edge(here, nh, nh2, there, nt)));
#if HATCHED
        bool same = all(bvec2(nt.w == nh.w, abs(there - here) <= u_depth_jump * here));
        vec3 dq = same ? ring_index(ring, there, vec2(AXES[r])) : lo;
        if (r < 2) {
            mx = max(mx, dq);
        } else {
            my = max(my, dq);
        }
#endif
    }
#if HATCHED
    // the largest index on the ring: an axis neighbour's, or the diagonal between the larger x
    // and y ones, D(x) + D(y) - D(p) (-inf unless both lie on this surface)
    vec3 top = max(max(mx, my), mx + my - ring.d);
    ink = any(bvec2(ink, any(greaterThanEqual(top, past))));
#endif
    ink = all(bvec2(ink, here > 0.0));    // background is paper (its neighbours ink their own side)
#if SLICES  // the slices' boundary and stipples (renderers/illustrative/slices.py)
    ink = any(bvec2(ink, texelFetch(u_slice, p, 0).r > 0.5));
#if SLICES > 1
    ink = any(bvec2(ink, texelFetch(u_stipple, p, 0).r > 0.5));
#endif
#endif
    vec3 colour = ink ? vec3(0.0) : u_paper;
#if FIBERS == 2
    // gray mode: the context's ink next to fibers turns gray (instead of thinning)
    colour = ink ? vec3(u_fiber_gray * clamp(fiber_near_count(p) / u_fiber_vanish, 0.0, 1.0)) : colour;
#endif
#if FIBERS
    vec4 fiber = texelFetch(u_fiber, p, 0);     // core: ink or the set's colour; halo: paper
    colour = fiber_coverage(fiber) > 0.5 ? fiber_rgb(fiber) : colour;
#endif
    f_color = vec4(colour, 1.0);
}

#endif
