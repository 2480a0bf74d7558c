// Fiber end points as dots on the brain surface (the thesis's future work, after Mesulam and
// Mufson 1982): a screen-facing pen-and-ink dot at each streamline end (the scene snaps the
// ends onto the context surface: renderers/base.py FiberSet.ends), pulled u_lift_mm towards
// the eye, so a dot on the cortex or just under it shows on it. Its radius is u_dot_mm in the
// world (perspective: the dot keeps its size to the brain as the view zooms), or u_dot_px
// image px where u_dot_mm is 0. An ink disc inside a paper rim of u_rim of its radius, as a
// fiber's core inside its halo, so a dot reads on the hatching; the rim lies a little deeper,
// so it never covers a neighbour's ink. Writes like fibers.glsl into the same targets,
// hidden by the surfaces alike.
#include "camera.glsl"

#if defined VERTEX_SHADER

in vec3 in_position;
out float g_depth;

void main() {
    vec4 p = u_view * vec4(in_position, 1.0);
    g_depth = -p.z;
    gl_Position = u_proj * p;
}

#elif defined GEOMETRY_SHADER

layout(points) in;
layout(triangle_strip, max_vertices = 4) out;
uniform vec2 u_viewport;
uniform float u_dot_px;
uniform float u_dot_mm;
in float g_depth[];
noperspective out vec2 v_local;
out float v_depth;
flat out float v_radius;

void main() {
    vec4 c = gl_in[0].gl_Position;
    if (c.w <= 0.0) {
        return;
    }
    // u_proj[1][1] / w: clip units per mm at this depth; half the viewport's px per clip unit
    float radius = u_dot_mm > 0.0 ? u_dot_mm * u_proj[1][1] / c.w * 0.5 * u_viewport.y : u_dot_px;
    vec2 s0 = (c.xy / c.w * 0.5 + 0.5) * u_viewport;
    for (int k = 0; k < 4; ++k) {
        vec2 o = vec2((k & 1) == 1 ? 1.0 : -1.0, k >= 2 ? 1.0 : -1.0) * radius;
        gl_Position = vec4(((s0 + o) / u_viewport * 2.0 - 1.0) * c.w, c.z, c.w);
        v_local = o;
        v_depth = g_depth[0];
        v_radius = radius;
        EmitVertex();
    }
    EndPrimitive();
}

#elif defined FRAGMENT_SHADER

uniform float u_lift_mm;
uniform float u_rim;
uniform vec3 u_color;
uniform vec3 u_paper;
#include "fiber_texel.glsl"
#ifndef SURFACES
#define SURFACES 1
#endif
#if SURFACES
#include "gbuffer_pack.glsl"
uniform usampler2D u_gbuffer;   // G-buffer: gb_depth = view depth of the nearest surface (0: none)
#endif
noperspective in vec2 v_local;
in float v_depth;
flat in float v_radius;
out vec4 f_fiber;

void main() {
    float r = length(v_local);
    if (r > v_radius) {
        discard;
    }
    bool rim = r > v_radius * (1.0 - u_rim);
    float depth = max(v_depth - u_lift_mm + (rim ? 1.0 : 0.0), 1e-3);
#if SURFACES
    float surface = gb_depth(texelFetch(u_gbuffer, ivec2(gl_FragCoord.xy), 0).xy);
    if (surface > 0.0 && surface < depth) {
        discard;
    }
#endif
    float ndc = -u_proj[2][2] + u_proj[3][2] / depth;
    gl_FragDepth = clamp(0.5 * ndc + 0.5, 0.0, 1.0);
    f_fiber = fiber_texel(rim ? u_paper : u_color);
}

#endif
