// Black and white: white paper, black strokes, black silhouettes from depth/normal/id steps.
// HATCHED: 0 when no surface is hatched (then no 'hatch' target exists).
#if defined VERTEX_SHADER

#include "fullscreen.glsl"

void main() {
    fullscreen_triangle();
}

#elif defined FRAGMENT_SHADER

uniform sampler2D u_position;
uniform sampler2D u_normal;
#if HATCHED
uniform sampler2D u_hatch;
#endif
uniform vec3 u_paper;
uniform int u_edge_px;          // silhouette neighbour distance (render px)
uniform float u_depth_jump;     // relative depth step that makes a silhouette
uniform float u_crease_cos;     // normals turning more than this (cos) make a line
out vec4 f_color;

bool edge(ivec2 p, ivec2 q, vec4 here, vec4 nh, ivec2 size) {
    q = clamp(q, ivec2(0), size - 1);
    vec4 there = texelFetch(u_position, q, 0);
    vec4 nt = texelFetch(u_normal, q, 0);
    if (nt.w != nh.w) {
        // an object boundary: inked on the nearer side only (background is infinitely far)
        return there.w <= 0.0 || there.w > here.w;
    }
    return there.w - here.w > u_depth_jump * here.w || dot(nh.xyz, nt.xyz) < u_crease_cos;
}

void main() {
    ivec2 p = ivec2(gl_FragCoord.xy);
    vec4 here = texelFetch(u_position, p, 0);
    bool ink = false;
    if (here.w > 0.0) {
        // the stroke first (one fetch): an inked pixel needs none of the 8 silhouette fetches
#if HATCHED
        ink = texelFetch(u_hatch, p, 0).r > 0.5;
#endif
        if (!ink) {
            ivec2 size = textureSize(u_position, 0);
            vec4 nh = texelFetch(u_normal, p, 0);
            ink = edge(p, p + ivec2(u_edge_px, 0), here, nh, size) || edge(p, p - ivec2(u_edge_px, 0), here, nh, size)
               || edge(p, p + ivec2(0, u_edge_px), here, nh, size) || edge(p, p - ivec2(0, u_edge_px), here, nh, size);
        }
    }
    f_color = vec4(ink ? vec3(0.0) : u_paper, 1.0);
}

#endif
