// Black and white: white paper, black strokes, black silhouettes from depth/normal/id steps.
// HATCHED: the hatching pass has drawn strokes AND silhouettes into 'hatch' (it fetches the
// neighbours anyway), so this reads one texel per pixel. HATCHED 0 (no surface hatched, no
// 'hatch' target): the silhouettes are found here.
#if defined VERTEX_SHADER

#include "fullscreen.glsl"

void main() {
    fullscreen_triangle();
}

#elif defined FRAGMENT_SHADER

#include "gbuffer_pack.glsl"
uniform usampler2D u_gbuffer;   // depth (0: background) + packed normal, id (gbuffer_pack.glsl)
#if HATCHED
uniform sampler2D u_hatch;
#endif
uniform vec3 u_paper;
uniform int u_edge_px;          // silhouette neighbour distance (render px)
uniform float u_depth_jump;     // relative depth step that makes a silhouette
uniform float u_crease_cos;     // normals turning more than this (cos) make a line
out vec4 f_color;
#if FIBERS
#include "fibers_near.glsl"
#endif
#ifndef SLICES
#define SLICES 0
#endif
#if SLICES  // cutting planes (renderers/illustrative/slices.py): 1 slices, 2 slices + stipples
uniform sampler2D u_slice;      // r: the slice's iso-line (1 = ink)
#if SLICES > 1
uniform sampler2D u_stipple;    // gray-matter dots (1 = ink)
#endif
#endif

bool edge(ivec2 p, ivec2 q, vec4 here, vec4 nh, ivec2 size) {
    q = clamp(q, ivec2(0), size - 1);
    uvec2 texel = texelFetch(u_gbuffer, q, 0).xy;
    vec4 there = vec4(0.0, 0.0, 0.0, gb_depth(texel));   // only the depth (w)
    vec4 nt = gb_unpack_normal(texel.y);
    if (nt.w != nh.w) {
        // an object boundary: inked on the nearer side only (background is infinitely far)
        return there.w <= 0.0 || there.w > here.w;
    }
    return there.w - here.w > u_depth_jump * here.w || dot(nh.xyz, nt.xyz) < u_crease_cos;
}

void main() {
    ivec2 p = ivec2(gl_FragCoord.xy);
#if FIBERS
    // fibers first (the thesis's order: fibers -> slices -> surface): a core is ink (or the set's
    // colour), a halo is paper, whatever lies behind (renderers/illustrative/fibers.py)
    vec4 fiber = texelFetch(u_fiber, p, 0);
    if (fiber.a > 0.25) {
        f_color = vec4(fiber.a > 0.75 ? fiber.rgb : u_paper, 1.0);
        return;
    }
#endif
    bool ink = false;
#if HATCHED
    ink = texelFetch(u_hatch, p, 0).r > 0.5;
#else
    uvec2 texel = texelFetch(u_gbuffer, p, 0).xy;
    vec4 here = vec4(0.0, 0.0, 0.0, gb_depth(texel));
    if (here.w > 0.0) {
        ivec2 size = textureSize(u_gbuffer, 0);
        vec4 nh = gb_unpack_normal(texel.y);
        ink = edge(p, p + ivec2(u_edge_px, 0), here, nh, size) || edge(p, p - ivec2(u_edge_px, 0), here, nh, size)
           || edge(p, p + ivec2(0, u_edge_px), here, nh, size) || edge(p, p - ivec2(0, u_edge_px), here, nh, size);
    }
#endif
#if SLICES  // the slices' boundary and stipples (renderers/illustrative/slices.py)
    ink = ink || texelFetch(u_slice, p, 0).r > 0.5;
#if SLICES > 1
    ink = ink || texelFetch(u_stipple, p, 0).r > 0.5;
#endif
#endif
    f_color = vec4(ink ? vec3(0.0) : u_paper, 1.0);
#if FIBERS == 2
    if (ink) {  // gray mode: the context's ink next to fibers turns gray (instead of thinning)
        float near = clamp(float(fiber_near_count(p)) / u_fiber_vanish, 0.0, 1.0);
        f_color = vec4(vec3(u_fiber_gray * near), 1.0);
    }
#endif
}

#endif
