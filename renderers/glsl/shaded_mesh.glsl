// Lit triangle mesh: interleaved world-mm position float32 and the unit normal's octahedral
// code (layout "3f 1u", 16 B a vertex, no indices; mesh_normal.glsl).
#include "camera.glsl"
#include "mesh_normal.glsl"

#if defined VERTEX_SHADER

in vec3 in_position;
in uint in_normal;     // mesh_normal_encode'd unit normal
out vec3 v_position;   // view space
out vec3 v_normal;     // view space

void main() {
    vec4 p = u_view * vec4(in_position, 1.0);
    v_position = p.xyz;
    v_normal = mat3(u_view) * mesh_normal_decode(in_normal);   // u_view is a rotation + translation: no inverse-transpose
    gl_Position = u_proj * p;
}

#elif defined FRAGMENT_SHADER

#include "lighting.glsl"
uniform vec4 u_color;
in vec3 v_position;
in vec3 v_normal;
out vec4 f_color;

void main() {
    f_color = vec4(headlight(u_color.rgb, v_normal, v_position), u_color.a);
}

#endif
