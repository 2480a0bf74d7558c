// The interaction overlay: anti-aliased lines and filled triangles given in whole-image pixels
// (x right, y down), drawn on top of the finished image (no depth test). A tile of a big image
// passes its origin in the whole image, so shapes continue across tile seams.
#if defined VERTEX_SHADER

uniform vec2 u_origin;  // whole-image pixel at this framebuffer's top-left corner
uniform vec2 u_size;    // framebuffer size in pixels
in vec2 in_position;
in vec4 in_color;
in vec2 in_edge;        // (signed distance across the line, half width), pixels
out vec4 v_color;
out vec2 v_edge;

void main() {
    vec2 p = (in_position - u_origin) / u_size;
    gl_Position = vec4(2.0 * p.x - 1.0, 1.0 - 2.0 * p.y, 0.0, 1.0);
    v_color = in_color;
    v_edge = in_edge;
}

#elif defined FRAGMENT_SHADER

in vec4 v_color;
in vec2 v_edge;
out vec4 f_color;

void main() {
    // Coverage ramps over one pixel at the line's edge; fills have distance 0: fully covered.
    float cover = clamp(v_edge.y + 0.5 - abs(v_edge.x), 0.0, 1.0);
    f_color = vec4(v_color.rgb, v_color.a * cover);
}

#endif
