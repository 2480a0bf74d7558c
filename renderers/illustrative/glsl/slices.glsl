// Slice faces of the cut (renderers/illustrative/slices.py): the context volume sampled on the
// plane, into the G-buffer (view depth, normal, id -1..-3) and the 'slice' target:
//   r: 1 on the iso-line (within u_line_px render px of it, by fwidth), else 0
//   g: code / 255, code = slice id 1..3, + 4 where the gray-matter map >= its threshold (GRAY)
// Outside the volume (value below its iso) the fragment is discarded: what lies behind shows.
#include "camera.glsl"
#include "gbuffer_pack.glsl"

#if defined VERTEX_SHADER

in vec4 in_corner;      // world xyz (mm), slice id 1..3
out vec3 v_world;
out vec3 v_view;
flat out int v_id;

void main() {
    vec4 p = u_view * vec4(in_corner.xyz, 1.0);
    v_world = in_corner.xyz;
    v_view = p.xyz;
    v_id = int(in_corner.w + 0.5);
    gl_Position = u_proj * p;
}

#elif defined FRAGMENT_SHADER

#ifndef GRAY
#define GRAY 0
#endif
uniform sampler3D u_volume;     // normalised context volume: iso at 0.5
uniform mat4 u_volume_tex;      // world mm -> its texture coordinates
#if GRAY
uniform sampler3D u_gray;       // normalised gray-matter map: threshold at 0.5
uniform mat4 u_gray_tex;
#endif
uniform vec3 u_side;            // +-1 per axis: the eye's side (the face normal)
uniform float u_line_px;        // iso-line width in render px
in vec3 v_world;
in vec3 v_view;
flat in int v_id;
layout(location = 0) out uvec2 f_gbuffer;   // gbuffer_pack.glsl
layout(location = 1) out vec2 f_slice;

float sample_at(sampler3D volume, mat4 to_tex, vec3 world) {
    vec3 t = (to_tex * vec4(world, 1.0)).xyz;
    if (any(lessThan(t, vec3(0.0))) || any(greaterThan(t, vec3(1.0)))) {
        return 0.0;     // beyond the grid: outside
    }
    return texture(volume, t).r;
}

void main() {
    float v = sample_at(u_volume, u_volume_tex, v_world) - 0.5;   // > 0 inside
    float px = fwidth(v);           // before the discard: derivatives need the whole quad
    if (v < 0.0) {
        discard;
    }
    bool ink = v < u_line_px * px;
    vec3 n = vec3(0.0);
    n[v_id - 1] = u_side[v_id - 1];
    int code = v_id;
#if GRAY
    if (sample_at(u_gray, u_gray_tex, v_world) >= 0.5) {
        code += 4;
    }
#endif
    f_gbuffer = gb_pack(-v_view.z, mat3(u_view) * n, -float(v_id));
    f_slice = vec2(ink ? 1.0 : 0.0, float(code) / 255.0);
}

#endif
