// The camera every program shares (renderers/view.py writes these, float32, column-major).
uniform mat4 u_view;   // world mm -> view space (eye at the origin, looking down -z)
uniform mat4 u_proj;   // view -> clip
