// Fiber end dots as lit spheres of radius u_radius_mm (sphere impostors: one point per end, where
// renderers/base.py FiberSet.ends places it, on the context surface). Why impostors and not a
// sphere mesh per dot: 4 vertices instead of hundreds, and the sphere is exact at any zoom. The
// geometry shader makes a view-facing square round the centre; the fragment shader keeps its disc,
// lifts each fragment onto the sphere's front half (normal and depth) and lights it with the
// surfaces' headlight, so a dot half sunk into the cortex reads as a lit dome, cut where it meets
// the surface, and whatever lies in front hides it by the ordinary depth test.
#include "camera.glsl"

#if defined VERTEX_SHADER

in vec3 in_position;
out vec3 g_center;   // view space

void main() {
    g_center = (u_view * vec4(in_position, 1.0)).xyz;
}

#elif defined GEOMETRY_SHADER

layout(points) in;
layout(triangle_strip, max_vertices = 4) out;
uniform float u_radius_mm;
in vec3 g_center[];
out vec2 v_local;        // -1..1 across the square, in radii
flat out vec3 v_center;  // view space

void main() {
    for (int k = 0; k < 4; ++k) {
        vec2 o = vec2((k & 1) == 1 ? 1.0 : -1.0, k >= 2 ? 1.0 : -1.0);
        gl_Position = u_proj * vec4(g_center[0] + vec3(o * u_radius_mm, 0.0), 1.0);
        v_local = o;
        v_center = g_center[0];
        EmitVertex();
    }
    EndPrimitive();
}

#elif defined FRAGMENT_SHADER

#include "lighting.glsl"
uniform vec4 u_color;
uniform float u_radius_mm;
in vec2 v_local;
flat in vec3 v_center;
out vec4 f_color;

void main() {
    float rr = dot(v_local, v_local);
    if (rr > 1.0) {
        discard;
    }
    vec3 normal = vec3(v_local, sqrt(1.0 - rr));   // view space: the front half faces the eye
    vec3 position = v_center + u_radius_mm * normal;
    vec4 clip = u_proj * vec4(position, 1.0);
    gl_FragDepth = clamp(0.5 * clip.z / clip.w + 0.5, 0.0, 1.0);   // the default depth range
    f_color = vec4(headlight(u_color.rgb, normal, position), 1.0);
}

#endif
