---VERTEX SHADER---
// overlay.glsl in the GLSL ES 2 dialect that kivy's shaders speak: the explorer window draws the
// overlay with it at input rate, on top of the (possibly moved) frame. The same vertices
// (shapes.tessellate) and the same coverage ramp, so the window's overlay is the renderer's.
#ifdef GL_ES
precision highp float;
#endif

uniform vec2 u_size;     // window size in pixels
attribute vec2 in_position;  // window pixels (x right, y down)
attribute vec4 in_color;
attribute vec2 in_edge;      // (signed distance across the line, half width), pixels
varying vec4 v_color;
varying vec2 v_edge;

void main() {
    vec2 p = in_position / u_size;
    gl_Position = vec4(2.0 * p.x - 1.0, 1.0 - 2.0 * p.y, 0.0, 1.0);
    v_color = in_color;
    v_edge = in_edge;
}

---FRAGMENT SHADER---
#ifdef GL_ES
precision highp float;
#endif

varying vec4 v_color;
varying vec2 v_edge;

void main() {
    // Coverage ramps over one pixel at the line's edge; fills have distance 0: fully covered.
    float cover = clamp(v_edge.y + 0.5 - abs(v_edge.x), 0.0, 1.0);
    gl_FragColor = vec4(v_color.rgb, v_color.a * cover);
}
