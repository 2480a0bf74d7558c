// Fibers as view-facing strips with depth-dependent halos (Everts et al. 2009).
// Each segment of a line strip becomes a screen-space quad (geometry shader), u_total_px wide on
// either side of the centre line and capped by half discs, so consecutive segments join round.
// Fragment at distance r (px) from the centre line: the core (r <= u_core_px) is the line, the
// rest its halo; both are written at the depth of the centre line pushed away from the eye by
// halo_depth_mm * r / u_total_px (FiberStyle.halo_depth). So where another fiber lies at about
// the same depth its core (pushed back little) wins over this halo (pushed back more): bundles
// stay bundles; where it lies more than halo_depth_mm behind, the halo covers it: a white gap
// that shows which fiber crosses in front. The depth test is among fibers only (gb_depth, cleared):
// a surface hides a fiber fragment when it lies in front of the fiber's centre line
// (gb_texel's view depth; SURFACES), so the context hides what is inside it while a halo still covers
// the surface its fiber lies on.
// Output f_fiber (fiber_texel.glsl): the core's colour or the halo's paper, covered (0 = no fiber:
// the clear value).
#include "camera.glsl"

#ifndef SURFACES
#define SURFACES 1      // 0: the scene has no surfaces (no G-buffer to hide fibers)
#endif
#if SURFACES
#include "gbuffer_pack.glsl"
uniform usampler2D u_gbuffer;   // G-buffer: gb_depth = view depth of the nearest surface (0: none)
#endif

#if defined VERTEX_SHADER

in vec3 in_position;
out float g_depth;              // view depth (mm)

void main() {
    vec4 p = u_view * vec4(in_position, 1.0);
    g_depth = -p.z;
    gl_Position = u_proj * p;
}

#elif defined GEOMETRY_SHADER

layout(lines) in;
layout(triangle_strip, max_vertices = 4) out;
uniform vec2 u_viewport;        // render px
uniform float u_total_px;       // core half width + halo (render px)
in float g_depth[];
noperspective out vec2 v_local; // (along the segment from its start, across) in px
flat out float v_len;           // segment length in px

#if SURFACES
// Behind the context at screen point s (px) for view depth z? Off the viewport: unknown, so no.
bool hidden(vec2 s, float z) {
    if (any(lessThan(s, vec2(0.0))) || any(greaterThanEqual(s, u_viewport))) {
        return false;
    }
    float w = gb_depth(texelFetch(u_gbuffer, ivec2(s), 0).xy);
    return w > 0.0 && w < z * (1.0 - 1e-5);
}
#endif

void main() {
    vec4 a = gl_in[0].gl_Position;
    vec4 b = gl_in[1].gl_Position;
    if (a.w <= 0.0 || b.w <= 0.0) {
        return;                 // behind the eye (never inside the scene's near plane)
    }
    vec2 sa = (a.xy / a.w * 0.5 + 0.5) * u_viewport;
    vec2 sb = (b.xy / b.w * 0.5 + 0.5) * u_viewport;
    vec2 d = sb - sa;
    float len = length(d);
    d = len > 1e-6 ? d / len : vec2(1.0, 0.0);
    vec2 n = vec2(-d.y, d.x);
#if SURFACES
    // Cull a segment the context hides at samples every <= 8 px along it (most of a brain-wide
    // tractogram lies inside the brain: without this its strips are rasterised only for every
    // fragment to be discarded). Partly hidden segments are cut per fragment below.
    int samples = int(clamp(ceil(len / 8.0), 1.0, 16.0));
    bool behind = true;
    for (int i = 0; i <= samples && behind; ++i) {
        float f = float(i) / float(samples);
        behind = hidden(mix(sa, sb, f), mix(g_depth[0], g_depth[1], f));
    }
    if (behind) {
        return;
    }
#endif
    float r = u_total_px;
    for (int k = 0; k < 4; ++k) {
        bool end = k >= 2;
        float side = (k & 1) == 1 ? 1.0 : -1.0;
        vec4 c = end ? b : a;
        vec2 s = (end ? sb : sa) + n * side * r + d * (end ? r : -r);
        gl_Position = vec4((s / u_viewport * 2.0 - 1.0) * c.w, c.z, c.w);
        v_local = vec2(end ? len + r : -r, side * r);
        v_len = len;
        EmitVertex();
    }
    EndPrimitive();
}

#elif defined FRAGMENT_SHADER

uniform float u_core_px;        // half width of the line (render px)
uniform float u_total_px;
uniform vec2 u_depth;           // (P22, P32) of the projection (tiles change only its x and y)
uniform float u_push;           // window-depth push per px from the centre line (see below)
uniform vec3 u_color;
uniform vec3 u_paper;          // a halo is paper
#include "fiber_texel.glsl"
noperspective in vec2 v_local;
flat in float v_len;
out vec4 f_fiber;

void main() {
    float along = clamp(v_local.x, 0.0, v_len);
    float r = length(vec2(v_local.x - along, v_local.y));
    if (r > u_total_px) {
        discard;
    }
    // t = ndc + P22 = P32 / view depth of the centre line, from the rasterised depth
    float t = 2.0 * gl_FragCoord.z - 1.0 + u_depth.x;
#if SURFACES
    float surface = gb_depth(texelFetch(u_gbuffer, ivec2(gl_FragCoord.xy), 0).xy);
    if (surface > 0.0 && surface * t > u_depth.y * (1.0 - 1e-5)) {
        discard;                // the surface lies in front of the centre line: hidden
    }
#endif
    // pushed back by dz = halo_depth_mm * r / total_px (view mm): window depth grows by
    // -P32 / 2 * dz / depth^2 = -dz t^2 / (2 P32) to first order (dz / depth < 1 %: exact enough,
    // and no division per fragment); u_push = -halo_depth_mm / (2 P32 total_px)
    gl_FragDepth = clamp(gl_FragCoord.z + u_push * r * t * t, 0.0, 1.0);
    f_fiber = fiber_texel(r <= u_core_px ? u_color : u_paper);
}

#endif
