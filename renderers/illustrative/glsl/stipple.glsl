// Gray-matter stipples (renderers/illustrative/slices.py): one instanced view-facing quad per dot
// of the CPU tile walk, a round dot of u_radius_px render px into the 'stipple' target.
// Kept when the gray-matter map is at or above its threshold at the dot's own centre (a world
// point: the same decision in both eyes of a stereo frame and in every tile; the pixel under the
// centre, as before, lies on another surface point in each eye, which kept a dot near the
// boundary for one eye only) and the pixel under the centre shows the dot's slice (this eye's
// occlusion): whole dots, never cut by the gray-matter boundary; each pixel only where the slice
// target shows its own slice (something in front hides the dot, another slice is not its paper).
// ANATOMY: no gray matter; an anatomy volume instead, its tones (0..1, slices.py's AnatomyTone)
// in a texture: a dot is kept where its rank in its tile (in_rank, a fraction in (0, 1)) is below
// tone ** u_gamma at its centre, so the dots' density follows the intensity.
#include "camera.glsl"

#ifndef ANATOMY
#define ANATOMY 0
#endif

#if defined VERTEX_SHADER

in vec4 in_point;       // world xyz (mm), slice id 1..3
uniform sampler2D u_slice;
uniform vec2 u_viewport;        // render px
uniform float u_radius_px;
#if ANATOMY
in float in_rank;               // the dot's rank among its tile's kept dots, (rank + 0.5) / kept
uniform sampler3D u_anatomy;    // the anatomy's tones: 0 at its low percentile, 1 at its high
uniform mat4 u_anatomy_tex;     // world mm -> its texture coordinates
uniform float u_gamma;          // density = tone ** gamma
#else
uniform sampler3D u_gray;       // normalised gray-matter map: threshold at 0.5 (slices.glsl)
uniform mat4 u_gray_tex;        // world mm -> its texture coordinates
#endif
out vec2 v_offset_px;
flat out int v_id;

int code_at(ivec2 p) {
    return int(texelFetch(u_slice, p, 0).g * 255.0 + 0.5);
}

#if ANATOMY
// the anatomy's density test (beyond the grid: no dot), at level 0 as a vertex shader must
bool kept_at(vec3 world) {
    vec3 t = (u_anatomy_tex * vec4(world, 1.0)).xyz;
    bool grid = all(greaterThanEqual(t, vec3(0.0))) && all(lessThanEqual(t, vec3(1.0)));
    return grid && in_rank < pow(textureLod(u_anatomy, t, 0.0).r, u_gamma);
}
#else
// slices.glsl's gray-matter test (beyond the grid: none), at level 0 as a vertex shader must
bool kept_at(vec3 world) {
    vec3 t = (u_gray_tex * vec4(world, 1.0)).xyz;
    bool grid = all(greaterThanEqual(t, vec3(0.0))) && all(lessThanEqual(t, vec3(1.0)));
    return grid && textureLod(u_gray, t, 0.0).r >= 0.5;
}
#endif

void main() {
    v_id = int(in_point.w + 0.5);
    vec4 clip = u_proj * (u_view * vec4(in_point.xyz, 1.0));
    vec2 corner = vec2(float(gl_VertexID & 1), float(gl_VertexID >> 1)) * 2.0 - 1.0;   // strip order
    v_offset_px = corner * (u_radius_px + 1.0);
    ivec2 centre = ivec2(floor((clip.xy / clip.w * 0.5 + 0.5) * u_viewport));
    bool inside = clip.w > 0.0 && all(greaterThanEqual(centre, ivec2(0)))
               && all(lessThan(centre, ivec2(u_viewport)));
    if (!inside || (code_at(centre) & 3) != v_id || !kept_at(in_point.xyz)) {
        gl_Position = vec4(2.0, 2.0, 2.0, 1.0);    // outside the clip volume: nothing drawn
        return;
    }
    clip.xy += v_offset_px * 2.0 / u_viewport * clip.w;
    gl_Position = clip;
}

#elif defined FRAGMENT_SHADER

uniform sampler2D u_slice;
uniform float u_radius_px;
in vec2 v_offset_px;
flat in int v_id;
out float f_stipple;

void main() {
    if (dot(v_offset_px, v_offset_px) > u_radius_px * u_radius_px) {
        discard;
    }
    int code = int(texelFetch(u_slice, ivec2(gl_FragCoord.xy), 0).g * 255.0 + 0.5);
    if ((code & 3) != v_id) {
        discard;
    }
    f_stipple = 1.0;
}

#endif
