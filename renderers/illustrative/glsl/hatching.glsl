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

#define MAX_WIDTH 4
#define MAX_OBJECTS 16
uniform sampler2D u_position;
uniform sampler2D u_normal;
uniform sampler2D u_ao;
uniform vec3 u_plane1;          // unit normals of the two families of hatching planes (world)
uniform vec3 u_plane2;
uniform float u_spacing_mm;     // plane spacing: line spacing in px times mm per px at the centre
uniform int u_width;            // neighbourhood radius in render pixels (1: the 8-neighbourhood)
uniform float u_cross_below;    // second layer where AO is darker than this
uniform float u_depth_jump;     // relative depth step that separates surfaces
uniform int u_style[MAX_OBJECTS];   // per object id: 0 none, 1 parallel, 2 cross
out float f_hatch;

bool crosses(ivec2 p, vec4 here, float id, vec3 plane, ivec2 size) {
    float d0 = floor(dot(here.xyz, plane) / u_spacing_mm);
    for (int j = -MAX_WIDTH; j <= MAX_WIDTH; ++j) {
        for (int i = -MAX_WIDTH; i <= MAX_WIDTH; ++i) {
            if (abs(i) > u_width || abs(j) > u_width) {
                continue;
            }
            ivec2 q = p + ivec2(i, j);
            if (any(lessThan(q, ivec2(0))) || any(greaterThanEqual(q, size))) {
                continue;
            }
            vec4 there = texelFetch(u_position, q, 0);
            if (texelFetch(u_normal, q, 0).w != id || abs(there.w - here.w) > u_depth_jump * here.w) {
                continue;
            }
            if (floor(dot(there.xyz, plane) / u_spacing_mm) > d0) {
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
        ink = crosses(p, here, id, u_plane1, size);
        if (!ink && style > 1 && texelFetch(u_ao, p, 0).r < u_cross_below) {
            ink = crosses(p, here, id, u_plane2, size);
        }
    }
    f_hatch = ink ? 1.0 : 0.0;
}

#endif
