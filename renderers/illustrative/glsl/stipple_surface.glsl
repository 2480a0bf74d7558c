// AO-guided stipples on 'stipple' surfaces (HatchStyle, renderers/illustrative/styles.py), decided in
// the SSAO pass: it has the fragment's AO, which sets the dot density, and is the pass with time
// to spare (the ink pass paid 8 ms of 39 at 880x720 on llvmpipe for these instructions run on
// every pixel, since a branch skips nothing there). A dot is written as ao = 1 (255), which the
// AO of a surface never reaches (it is stored at most 254/255, AO_MAX): SSAO_DOT in hatching.glsl.
#include "gbuffer_world.glsl"
#ifndef MAX_OBJECTS
#error MAX_OBJECTS comes from Python (renderers/illustrative/styles.py), passed as a #define
#endif
uniform vec4 u_object[MAX_OBJECTS];   // x: style (3 = stipple), w: 1 / line spacing (mm) (hatching.glsl)
uniform vec3 u_centre;          // scene centre minus the G-buffer origin (mm)
uniform float u_dot_mm;         // stipple dot radius (mm at the scene centre)
uniform float u_stipple_base;   // dot density where AO = 1 ...
uniform float u_stipple_gain;   // ... plus this times (1 - AO)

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
bool stipple(vec3 c, vec3 n_world, float ao, float inv_cell) {
    float cell = 1.0 / inv_cell;
    float density = clamp(u_stipple_base + u_stipple_gain * (1.0 - ao), 0.0, 1.0);
    vec3 id = floor(c * inv_cell);
    uvec3 h = pcg3d(uvec3(ivec3(id)));
    float rank = float((h.x ^ h.y ^ h.z) & 0xFFFFFFu) / 16777216.0;
    vec3 jitter = vec3(h & uvec3(0xFFFFFFu)) / 16777216.0;
    vec3 dv = c - (id + 0.2 + 0.6 * jitter) * cell;
    float along = dot(dv, n_world) * inversesqrt(dot(n_world, n_world));
    float r = min(u_dot_mm, 0.2 * cell);
    return rank < density && abs(along) < 0.5 * cell && dot(dv, dv) - along * along < r * r;
}

// Whether pixel p (view depth here, view normal n, object id) is a dot of a stipple surface.
bool stipple_dot(ivec2 p, float here, vec3 n, float id, float ao) {
    vec4 look = u_object[clamp(int(id + 0.5), 0, MAX_OBJECTS - 1)];
    return all(bvec2(int(look.x) == 3,
                     stipple(gb_world(here, p).xyz - u_centre, u_view_to_world * n, ao, look.w)));
}
