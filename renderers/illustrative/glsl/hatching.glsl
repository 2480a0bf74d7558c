// Screen-space hatching: the plane-crossing test over each fragment's neighbourhood.
// A fragment is on a stroke when d(p) = dot(p, n_plane) / spacing crosses an integer between it
// and a neighbour (of the same object, no depth jump); only the lower side is inked, so a
// stroke is u_width pixels wide across (times |gx|+|gy| / |g|, 1..1.41 with its direction)
// whatever the surface's angle: a steep surface packs strokes closer, never makes them wider.
#if defined VERTEX_SHADER

#include "fullscreen.glsl"

void main() {
    fullscreen_triangle();
}

#elif defined FRAGMENT_SHADER

#ifndef WIDTH
#define WIDTH 1             // neighbourhood radius in render px: compiled in (one program per width),
#endif                      // so the loop is exactly (2 WIDTH + 1)^2 and unrolls, no skipped iterations
#define MAX_OBJECTS 16
uniform sampler2D u_position;
uniform sampler2D u_normal;
uniform sampler2D u_ao;
uniform vec3 u_plane1;          // unit normals of the two families of hatching planes (world)
uniform vec3 u_plane2;
uniform float u_spacing_mm;     // plane spacing: line spacing in px times mm per px at the centre
uniform float u_cross_below;    // second layer where AO is darker than this
uniform float u_depth_jump;     // relative depth step that separates surfaces
uniform int u_style[MAX_OBJECTS];   // per object id: 0 none, 1 parallel, 2 cross
out float f_hatch;

// Both layers in one walk over the neighbourhood (each neighbour fetched once, not once per
// layer): inked when plane 1 crosses, or, with `second`, plane 2 crosses.
bool crosses(ivec2 p, vec4 here, float id, bool second, ivec2 size) {
    float d1 = floor(dot(here.xyz, u_plane1) / u_spacing_mm);
    float d2 = floor(dot(here.xyz, u_plane2) / u_spacing_mm);
    for (int j = -WIDTH; j <= WIDTH; ++j) {
        for (int i = -WIDTH; i <= WIDTH; ++i) {
            if (i == 0 && j == 0) {
                continue;           // a fragment never crosses its own plane index
            }
            ivec2 q = p + ivec2(i, j);
            if (any(lessThan(q, ivec2(0))) || any(greaterThanEqual(q, size))) {
                continue;
            }
            vec4 there = texelFetch(u_position, q, 0);
            if (texelFetch(u_normal, q, 0).w != id || abs(there.w - here.w) > u_depth_jump * here.w) {
                continue;
            }
            if (floor(dot(there.xyz, u_plane1) / u_spacing_mm) > d1
                || (second && floor(dot(there.xyz, u_plane2) / u_spacing_mm) > d2)) {
                return true;
            }
        }
    }
    return false;
}

void main() {
    ivec2 p = ivec2(gl_FragCoord.xy);
    ivec2 size = textureSize(u_position, 0);
    vec4 here = texelFetch(u_position, p, 0);
    float id = texelFetch(u_normal, p, 0).w;
    int style = id > 0.0 ? u_style[clamp(int(id + 0.5), 0, MAX_OBJECTS - 1)] : 0;
    bool ink = false;
    if (style > 0) {
        bool second = style > 1 && texelFetch(u_ao, p, 0).r < u_cross_below;
        ink = crosses(p, here, id, second, size);
    }
    f_hatch = ink ? 1.0 : 0.0;
}

#endif
