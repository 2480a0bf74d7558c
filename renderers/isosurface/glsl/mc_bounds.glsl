// Marching cubes, bounds pass: every active cell (from the compaction's buffer) as a point on
// a 1x1 pair of RGBA32F targets with MAX blending: the max corner of its world box and minus
// its min corner, so the mesh's bounds (to within one cell) come without reading it back.
#include "mc_cell.glsl"

#if defined VERTEX_SHADER
in uint in_cell;
uniform mat4 u_affine;  // voxel -> world mm

flat out vec3 v_hi;
flat out vec3 v_neg_lo;

void main() {
    vec3 lo, hi;
    cell_box(cell_of_index(int(in_cell)), u_affine, lo, hi);
    v_hi = hi;
    v_neg_lo = -lo;
    gl_Position = vec4(0.0, 0.0, 0.0, 1.0);
}

#elif defined FRAGMENT_SHADER
flat in vec3 v_hi;
flat in vec3 v_neg_lo;
layout(location = 0) out vec4 out_hi;
layout(location = 1) out vec4 out_neg_lo;

void main() {
    out_hi = vec4(v_hi, 1.0);
    out_neg_lo = vec4(v_neg_lo, 1.0);
}
#endif
