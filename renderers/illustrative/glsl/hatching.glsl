// Screen-space hatching: the plane-crossing test over each fragment's neighbourhood, plus the
// silhouettes (one walk over the neighbours serves both, so the composition fetches one texel).
// A fragment is on a stroke when the distance index d(p) / spacing crosses an integer between
// it and a neighbour within the stroke radius w (same object, no depth jump); only the lower
// side is inked, so a stroke is w pixels wide across (times |gx|+|gy| / |g|, 1..1.41 with its
// direction) whatever the surface's angle: a steep surface packs strokes closer, never wider.
// w follows AO: u_width where open, + ceil(u_wide (1 - AO / u_wide_below)) where darker.
// Distance functions (DISTANCE, HatchStyle.distance), c = position - scene centre, n a layer's
// unit direction, L = u_bend_mm; all have |grad d| = 1 at c = 0 and are steady (C1) elsewhere:
//   0 plane     d = n.c
//   1 bent      d = n.c + |c - (n.c) n|^2 / 2L     planes bent into paraboloids about the centre
//   2 cylinder  d = |P(c + L n)| - L                cylinders about axis a (P removes a), behind
//   3 sphere    d = |c + L n| - L                   spheres about a point L behind the centre
#if defined VERTEX_SHADER

#include "fullscreen.glsl"

void main() {
    fullscreen_triangle();
}

#elif defined FRAGMENT_SHADER

#ifndef DISTANCE
#define DISTANCE 0
#endif
#include "gbuffer_pack.glsl"
#include "gbuffer_world.glsl"
#define MAX_OBJECTS 16
#define LAYERS 3
uniform usampler2D u_gbuffer;   // depth (gb_world rebuilds xyz minus the origin) + packed normal, id
uniform sampler2D u_ao;
uniform vec3 u_plane[MAX_OBJECTS * LAYERS];   // per object id, per layer: unit direction (world)
uniform vec3 u_axis[MAX_OBJECTS * LAYERS];    // per layer: cylinder axis (DISTANCE 2)
uniform float u_offset[MAX_OBJECTS * LAYERS]; // fract(d(centre) / spacing), float64 on the CPU
uniform float u_inv_spacing[MAX_OBJECTS];     // 1 / plane spacing (mm), per object
uniform int u_style[MAX_OBJECTS];             // 0 none/contour, 1 parallel, 2 cross, 3 stipple
uniform float u_cross_below[MAX_OBJECTS];     // layer 2 where AO is darker than this
uniform float u_dark_below[MAX_OBJECTS];      // layer 3 where AO is darker than this
uniform vec3 u_centre;          // scene centre minus the G-buffer origin (mm)
uniform float u_bend_mm;        // L above
uniform int u_width;            // stroke radius where AO = 1 (render px)
uniform int u_wide;             // extra radius at AO = 0
uniform float u_wide_below;     // strokes widen where AO is below this
uniform int u_edge_px;          // silhouette neighbour distance (render px)
uniform float u_depth_jump;     // relative depth step that separates surfaces
uniform float u_crease_cos;     // normals turning more than this (cos) make a line
uniform float u_dot_mm;         // stipple dot radius (mm at the scene centre)
uniform float u_stipple_base;   // dot density where AO = 1 ...
uniform float u_stipple_gain;   // ... plus this times (1 - AO)
out float f_hatch;
#if FIBERS
#include "fibers_near.glsl"
#endif

// One object's layers, gathered from the uniform arrays once per fragment (not per neighbour:
// an array indexed by the fragment's object id is a per-lane gather on a CPU rasteriser).
struct Layers {
    vec3 n[LAYERS];
    vec3 axis[LAYERS];
    float offset[LAYERS];
    float inv_spacing;
    int count;
};

Layers layers_of(int object, int count) {
    Layers l;
    for (int k = 0; k < LAYERS; ++k) {
        l.n[k] = u_plane[object * LAYERS + k];
        l.axis[k] = u_axis[object * LAYERS + k];
        l.offset[k] = u_offset[object * LAYERS + k];
    }
    l.inv_spacing = u_inv_spacing[object];
    l.count = count;
    return l;
}

float distance_mm(vec3 c, vec3 n, vec3 ax) {
#if DISTANCE == 0
    return dot(c, n);
#elif DISTANCE == 1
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

float plane_index(vec3 q, Layers l, int k) {
    return floor(distance_mm(q - u_centre, l.n[k], l.axis[k]) * l.inv_spacing + l.offset[k]);
}

// Silhouette between this fragment and neighbour q (as the plain composition draws it): an
// object boundary is inked on the nearer side only (background is infinitely far).
bool edge(vec4 here, vec4 nh, vec4 there, vec4 nt) {
    if (nt.w != nh.w) {
        return there.w <= 0.0 || there.w > here.w;
    }
    return there.w - here.w > u_depth_jump * here.w || dot(nh.xyz, nt.xyz) < u_crease_cos;
}

uvec3 pcg3d(uvec3 v) {
    v = v * 1664525u + 1013904223u;
    v.x += v.y * v.z; v.y += v.z * v.x; v.z += v.x * v.y;
    v ^= v >> 16u;
    v.x += v.y * v.z; v.y += v.z * v.x; v.z += v.x * v.y;
    return v;
}

// AO-guided stipples, world space (fixed on the surface, the same in every tile): a jittered
// grid of points, cell = the object's line spacing, each with a rank; a point whose rank is
// below the density (more where AO is dark) is a dot of radius u_dot_mm in the tangent plane
// if it lies within half a cell of the surface. Points sit in the middle 60 % of their cell
// and dots are at most 0.2 cells wide, so only the fragment's own cell is tested (1 hash, not 8).
bool stipple(vec3 c, vec3 n_world, float ao, float cell) {
    float density = clamp(u_stipple_base + u_stipple_gain * (1.0 - ao), 0.0, 1.0);
    vec3 id = floor(c / cell);
    uvec3 h = pcg3d(uvec3(ivec3(id)));
    float rank = float((h.x ^ h.y ^ h.z) & 0xFFFFFFu) / 16777216.0;
    vec3 jitter = vec3(h & uvec3(0xFFFFFFu)) / 16777216.0;
    vec3 dv = c - (id + 0.2 + 0.6 * jitter) * cell;
    float along = dot(dv, n_world);
    float r = min(u_dot_mm, 0.2 * cell);
    return rank < density && abs(along) < 0.5 * cell && dot(dv, dv) - along * along < r * r;
}

const ivec2 RING[8] = ivec2[8](ivec2(1, 0), ivec2(-1, 0), ivec2(0, 1), ivec2(0, -1),
                              ivec2(1, 1), ivec2(-1, 1), ivec2(1, -1), ivec2(-1, -1));

// The plane-crossing test over the square of radius w needs only its ring of 8 (the 8-neighbourhood
// when w = 1): a (locally linear) index is largest on the square at a corner, so "some pixel
// within w is past the next plane" is "some ring pixel is" -- 8 fetches for any width, not
// (2w + 1)^2 - 1. The 4 axis pixels u_edge_px away give the silhouettes (the same fetches when
// w = u_edge_px, the usual case; 4 more otherwise, e.g. where AO widened the stroke).
bool ink_at(ivec2 p, vec4 here, vec4 nh, Layers l, int w, ivec2 size) {
    float d[LAYERS];
    for (int k = 0; k < LAYERS; ++k) {
        d[k] = k < l.count ? plane_index(here.xyz, l, k) : 0.0;
    }
    bool strokes = l.count > 0 && w > 0;
    bool shared = w == u_edge_px;
    for (int r = 0; r < 8; ++r) {
        bool axis = shared && r < 4;
        if (!strokes && !axis) {
            continue;
        }
        ivec2 q = p + RING[r] * w;
        if (any(lessThan(q, ivec2(0))) || any(greaterThanEqual(q, size))) {
            continue;   // beyond the image: no neighbour (the tile overlap covers tiles)
        }
        uvec2 texel = texelFetch(u_gbuffer, q, 0).xy;   // one fetch per neighbour
        vec4 there = gb_world(gb_depth(texel), q);
        vec4 nt = gb_unpack_normal(texel.y);
        if (axis && edge(here, nh, there, nt)) {
            return true;
        }
        if (!strokes || nt.w != nh.w || abs(there.w - here.w) > u_depth_jump * here.w) {
            continue;
        }
        for (int k = 0; k < LAYERS; ++k) {
            if (k < l.count && plane_index(there.xyz, l, k) > d[k]) {
                return true;
            }
        }
    }
    if (!shared) {
        for (int r = 0; r < 4; ++r) {
            ivec2 q = clamp(p + RING[r] * u_edge_px, ivec2(0), size - 1);
            uvec2 texel = texelFetch(u_gbuffer, q, 0).xy;
            if (edge(here, nh, gb_world(gb_depth(texel), q), gb_unpack_normal(texel.y))) {
                return true;
            }
        }
    }
    return false;
}

void main() {
    ivec2 p = ivec2(gl_FragCoord.xy);
    ivec2 size = textureSize(u_gbuffer, 0);
    uvec2 texel = texelFetch(u_gbuffer, p, 0).xy;
    vec4 here = gb_world(gb_depth(texel), p);
    f_hatch = 0.0;
    if (here.w <= 0.0) {
        return;     // background: paper
    }
    vec4 nh = gb_unpack_normal(texel.y);
    int object = clamp(int(nh.w + 0.5), 0, MAX_OBJECTS - 1);
    int style = u_style[object];
    int layers = 0;
    int w = u_width;
    if (style > 0) {
        float ao = texelFetch(u_ao, p, 0).r;
        w = u_width + int(ceil(float(u_wide) * clamp(1.0 - ao / u_wide_below, 0.0, 1.0)));
        if (style == 3) {
            if (stipple(here.xyz - u_centre, normalize(u_view_to_world * nh.xyz), ao,
                        1.0 / u_inv_spacing[object])) {
                f_hatch = 1.0;
                return;
            }
        } else {
            layers = style == 1 ? 1 : 1 + int(ao < u_cross_below[object]) + int(ao < u_dark_below[object]);
        }
    }
#if FIBERS == 1
    w = fiber_thinned_width(p, w);  // strokes thin out and vanish around fibers (fibers_near.glsl)
#endif
    f_hatch = ink_at(p, here, nh, layers_of(object, layers), w, size) ? 1.0 : 0.0;
}

#endif
