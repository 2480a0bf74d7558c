// Floor for `touchframe bench render`: a depth-only draw of the scene's meshes (layout
// "3f 4x": the position of the interleaved position + normal-code vbo), no colour output. What
// rasterising the triangles costs before any shading.
#include "camera.glsl"

#if defined VERTEX_SHADER

in vec3 in_position;

void main() {
    gl_Position = u_proj * (u_view * vec4(in_position, 1.0));
}

#elif defined FRAGMENT_SHADER

void main() {
}

#endif
