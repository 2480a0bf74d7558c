// Fibers as plain lines in one colour per tractogram (one line strip per streamline,
// drawn with glMultiDrawArraysIndirect).
#include "camera.glsl"

#if defined VERTEX_SHADER

in vec3 in_position;

void main() {
    gl_Position = u_proj * (u_view * vec4(in_position, 1.0));
}

#elif defined FRAGMENT_SHADER

uniform vec4 u_color;
out vec4 f_color;

void main() {
    f_color = u_color;
}

#endif
