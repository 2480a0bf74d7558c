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
#include "mesh_normal.glsl"

#if defined VERTEX_SHADER

in vec3 in_position;
in uint in_normal;     // mesh_normal_encode'd unit normal
uniform vec3 u_origin;
out vec3 v_world;
out vec3 v_view;      // view-space position (eye at the origin, looking down -z)
out vec3 v_normal;    // view-space normal

void main() {
    v_world = in_position - u_origin;
    vec4 p = u_view * vec4(v_world, 1.0);    // u_view: of the world shifted by -u_origin
    v_view = p.xyz;
    v_normal = mat3(u_view) * mesh_normal_decode(in_normal);   // rotation + translation: no inverse-transpose
    gl_Position = u_proj * p;
}

#elif defined FRAGMENT_SHADER

uniform float u_object_id;   // 1, 2, ...; 0 is the background (the clear value)
in vec3 v_world;
in vec3 v_view;
in vec3 v_normal;
layout(location = 0) out uvec2 f_gbuffer;
#ifndef CUT
#define CUT 0   // GLSL does not read an undefined name as 0 (Mesa does; others fail)
#endif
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
    vec3 n = normalize(v_normal);
    // Two-sided: marching-cubes normals may point in or out; SSAO and silhouettes compare
    // normals, so every stored normal faces the eye.
    if (dot(n, -v_view) < 0.0) {
        n = -n;
    }
    f_gbuffer = gb_pack(-v_view.z, n, u_object_id);
}

#endif
