// The G-buffer stores no position, only the linear view depth (gb_texel's r: 4 B/px instead
// of RGBA32F's 16): a pass that needs the position rebuilds it from the pixel and its depth.
// Pixel centre c (render px of this view or tile), depth d (mm): view position
//   v = d * (c * u_gb_ray.xy + u_gb_ray.zw, -1)
// (u_gb_ray from the view's own projection, a tile's cropped one included), then
//   world - origin = u_view_to_world * v + u_gb_eye,   u_gb_eye = eye - origin (float64 on the CPU)
// so the result is relative to the G-buffer origin like the positions stored before, and its
// per-pixel error is float32's of the eye distance (|v|), not of the world coordinates: a scene
// 1e5 mm from the world origin hatches as it does at the origin (renderers/illustrative/styles.py).
// The numpy twin is renderers/illustrative/gbuffer.py (world_positions).
uniform vec4 u_gb_ray;
uniform vec3 u_gb_eye;
uniform mat3 u_view_to_world;   // rotation: view -> world (R^T)

// The view position v of pixel p at view depth d (mm); d = 1: the ray through p.
vec3 gb_view(float d, ivec2 p) {
    return vec3((vec2(p) + 0.5) * u_gb_ray.xy + u_gb_ray.zw, -1.0) * d;
}

// xyz: world position minus the G-buffer origin (mm), w: view depth d (mm; 0: background) of
// pixel p (gb_depth of its texel: the caller fetches the texel once for depth, normal and id)
vec4 gb_world(float d, ivec2 p) {
    return vec4(u_view_to_world * gb_view(d, p) + u_gb_eye, d);
}
