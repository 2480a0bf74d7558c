// G-buffer: one RG32UI texel (gbuffer, gbuffer_pack.glsl): linear view depth (the hatching rebuilds
// the position from it, gbuffer_world.glsl) + packed view-space normal and object id; depth test.
// The vertices are moved by -u_origin (the scene centre snapped to a multiple of 1024 mm, exact
// in float32; 0 for scenes near the world origin) BEFORE the view transform, and u_view is the
// view matrix of that shifted world (renderers/illustrative/renderer.py, float64 on the CPU): a
// volume 1e5 mm away gets view coordinates, so depths, without float32's cancellation of two
// 1e5 mm numbers (styles.py, "far away").
// Interleaved world-mm position float32 and the unit normal's octahedral code (layout "3f 1u",
// 16 B a vertex, no indices; mesh_normal.glsl), as the shaded renderer.
#include "camera.glsl"
#include "gbuffer_pack.glsl"
#include "gbuffer_world.glsl"
#include "mesh_normal.glsl"
#ifndef CUT
#define CUT 0   // GLSL does not read an undefined name as 0 (Mesa does; others fail)
#endif

#if defined VERTEX_SHADER

in vec3 in_position;
in uint in_normal;     // mesh_normal_encode'd unit normal
uniform vec3 u_origin;
#if CUT
out vec3 v_world;
#endif
out vec3 v_normal;    // view-space normal

void main() {
    vec4 p = u_view * vec4(in_position - u_origin, 1.0);    // u_view: of the world shifted by -u_origin
#if CUT
    v_world = in_position - u_origin;
#endif
    v_normal = mat3(u_view) * mesh_normal_decode(in_normal);   // rotation + translation: no inverse-transpose
    gl_Position = u_proj * p;
}

#elif defined FRAGMENT_SHADER

uniform float u_object_id;   // 1, 2, ...; 0 is the background (the clear value)
#if CUT
in vec3 v_world;
#endif
in vec3 v_normal;
layout(location = 0) out uvec2 f_gbuffer;
#if CUT  // cutting planes (renderers/illustrative/slices.py): the octant facing the eye is cut away
uniform vec3 u_cut_point;    // the three plane positions, minus u_origin like v_world
uniform vec3 u_cut_side;     // +-1 per axis: the eye's side of each plane
uniform float u_cut;         // 1 for context surfaces, 0 for objects (never cut)
#endif

void main() {
#if CUT
    if (u_cut > 0.5 && all(greaterThan((v_world - u_cut_point) * u_cut_side, vec3(0.0)))) {
        discard;
    }
#endif
    // Two-sided: marching-cubes normals may point in or out; SSAO and silhouettes compare
    // normals, so every stored normal faces the eye (the ray towards the fragment, not its
    // position: the same sign, no varying). No normalize: the octahedral code divides by |n|_1.
    vec3 n = v_normal;
    if (dot(n, gb_view(1.0, ivec2(gl_FragCoord.xy))) > 0.0) {
        n = -n;
    }
    // The linear view depth -z: 1 / gl_FragCoord.w (clip w = -z for a perspective projection),
    // what a perspective-correct varying of -z would give (its z / w is the constant -1).
    f_gbuffer = gb_pack(1.0 / gl_FragCoord.w, n, u_object_id);
}

#endif
