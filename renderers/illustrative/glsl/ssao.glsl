// Screen-space ambient occlusion, 16 samples on a disc, depth AND normal difference, no blur.
// The formula is in renderers/illustrative/renderer.py (ssao docstring); keep the two in step.
#if defined VERTEX_SHADER

#include "fullscreen.glsl"

void main() {
    fullscreen_triangle();
}

#elif defined FRAGMENT_SHADER

#include "gbuffer_pack.glsl"

#ifndef SAMPLES
#define SAMPLES 16  // SsaoStyle.samples passes another count as a define
#endif
uniform usampler2D u_gbuffer;   // depth + packed view normal + object id (gbuffer_pack.glsl)
uniform float u_radius_mm;      // disc radius R in the world
uniform float u_px_per_mm;      // render pixels per mm at view depth 1 mm (proj[1][1] * h / 2)
uniform float u_max_radius_px;  // the disc never exceeds this (the renderer's tile overlap)
uniform float u_strength;
out float f_ao;
#ifndef STIPPLED
#define STIPPLED 0      // some surface has the 'stipple' style: its dots go into this target
#endif
#define AO_MAX (254.0 / 255.0)  // the most AO stored: 255 marks a stipple dot (stipple_surface.glsl)
#if STIPPLED
#include "stipple_surface.glsl"
#endif

void main() {
    ivec2 p = ivec2(gl_FragCoord.xy);
    ivec2 size = textureSize(u_gbuffer, 0);
    uvec2 texel = texelFetch(u_gbuffer, p, 0).xy;
    float here = gb_depth(texel);
    if (here <= 0.0) {
        f_ao = AO_MAX;
        return;
    }
    vec3 n = gb_unpack_normal(texel.y).xyz;
    float radius_px = clamp(u_radius_mm * u_px_per_mm / here, 1.0, u_max_radius_px);
    float occlusion = 0.0;
    for (int i = 0; i < SAMPLES; ++i) {
        // Vogel spiral: evenly spread over the disc, the same for every pixel (no noise to blur)
        float r = sqrt((float(i) + 0.5) / float(SAMPLES));
        float a = float(i) * 2.39996323;
        ivec2 q = p + ivec2(round(radius_px * r * vec2(cos(a), sin(a))));
        if (any(lessThan(q, ivec2(0))) || any(greaterThanEqual(q, size))) {
            continue;
        }
        uvec2 there = texelFetch(u_gbuffer, q, 0).xy;   // one fetch: depth and normal
        float depth = gb_depth(there);
        if (depth <= 0.0) {
            continue;   // background occludes nothing
        }
        float dz = here - depth;   // > 0: the sample is nearer the eye than this fragment
        float range = dz > 1e-3 * here ? clamp(2.0 - dz / u_radius_mm, 0.0, 1.0) : 0.0;
        vec3 ni = gb_unpack_normal(there.y).xyz;
        occlusion += range * clamp(1.0 - dot(n, ni), 0.0, 1.0);
    }
    f_ao = clamp(1.0 - u_strength * occlusion / float(SAMPLES), 0.0, AO_MAX);
#if STIPPLED
    vec4 nid = gb_unpack_normal(texel.y);
    f_ao = stipple_dot(p, here, nid.xyz, nid.w, f_ao) ? 1.0 : f_ao;
#endif
}

#endif
