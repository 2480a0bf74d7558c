// Red/cyan anaglyph, one eye at a time: the eye's image (u_image, the image size) -> its
// luminance (Rec. 709 weights on the stored values, as renderers.png.to_bw) in every channel.
// The caller's colour mask picks the channels: red for the left eye, green and blue for the
// right, so the two draws build the anaglyph in one target without reading what they write.
#if defined VERTEX_SHADER

#include "fullscreen.glsl"

void main() {
    fullscreen_triangle();
}

#elif defined FRAGMENT_SHADER

uniform sampler2D u_image;
out vec4 f_color;

void main() {
    vec3 c = texelFetch(u_image, ivec2(gl_FragCoord.xy), 0).rgb;
    float luma = dot(c, vec3(0.2126, 0.7152, 0.0722));
    f_color = vec4(vec3(luma), 1.0);
}

#endif
