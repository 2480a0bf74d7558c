// Marching cubes, extraction pass (active cells only, from the compaction's buffer): each
// cell's triangles, captured by transform feedback (interleaved out_position: world mm,
// float32, and out_normal: the unit normal's octahedral code, mesh_normal.glsl; the "3f 1u"
// layout, 16 B a vertex) into a buffer the count pass sized exactly.
// No fragment stage: the rasterizer is off.
#include "mc_cell.glsl"
#include "mesh_normal.glsl"

#if defined VERTEX_SHADER
in uint in_cell;  // an active cell's index (x fastest)

out Cell {
    flat int cube;
    flat ivec3 base;
    flat vec4 lo;  // corner values 0..3
    flat vec4 hi;  // corner values 4..7
} cell;

void main() {
    ivec3 base = cell_of_index(int(in_cell)) * u_stride;
    float v[8];
    int cube = 0;
    for (int k = 0; k < 8; ++k) {
        v[k] = voxel(base + corner_offset(k) * u_stride);
        if (v[k] > u_iso) cube |= 1 << k;
    }
    cell.cube = cube;
    cell.base = base;
    cell.lo = vec4(v[0], v[1], v[2], v[3]);
    cell.hi = vec4(v[4], v[5], v[6], v[7]);
}

#elif defined GEOMETRY_SHADER
layout(points) in;
layout(triangle_strip, max_vertices = MAX_VERTICES) out;

in Cell {
    flat int cube;
    flat ivec3 base;
    flat vec4 lo;
    flat vec4 hi;
} cell[];

uniform mat4 u_affine;         // voxel -> world mm (oblique allowed)
uniform mat3 u_normal_matrix;  // inverse transpose of the affine's 3x3: gradients to world
uniform bool u_mirror;         // det(affine) < 0: swap two vertices to keep the winding

out vec3 out_position;
flat out uint out_normal;  // mesh_normal_encode (flat: an integer output)

// Central differences over one stride: at stride s the grid only sees every s-th voxel, and a
// one-voxel difference at a coarse corner is often zero in a mask.
vec3 gradient(ivec3 p) {
    int s = u_stride;
    return vec3(voxel_clamped(p + ivec3(s, 0, 0)) - voxel_clamped(p - ivec3(s, 0, 0)),
                voxel_clamped(p + ivec3(0, s, 0)) - voxel_clamped(p - ivec3(0, s, 0)),
                voxel_clamped(p + ivec3(0, 0, s)) - voxel_clamped(p - ivec3(0, 0, s)));
}

void main() {
    int cube = cell[0].cube;
    int n = triangle_count(cube);
    float v[8] = float[8](cell[0].lo.x, cell[0].lo.y, cell[0].lo.z, cell[0].lo.w,
                          cell[0].hi.x, cell[0].hi.y, cell[0].hi.z, cell[0].hi.w);
    ivec3 base = cell[0].base;
    for (int t = 0; t < n; ++t) {
        vec3 p[3];
        vec3 g[3];
        for (int k = 0; k < 3; ++k) {
            int e = table_edge(cube, 3 * t + (u_mirror && k > 0 ? 3 - k : k));
            int a = e & 7;
            int b = e >> 3;
            float w = (u_iso - v[a]) / (v[b] - v[a]);  // v[a] <= iso < v[b] or the reverse
            ivec3 pa = base + corner_offset(a) * u_stride;
            ivec3 pb = base + corner_offset(b) * u_stride;
            p[k] = (u_affine * vec4(mix(vec3(pa), vec3(pb), w), 1.0)).xyz;
            g[k] = mix(gradient(pa), gradient(pb), w);
        }
        vec3 face = cross(p[1] - p[0], p[2] - p[0]);
        for (int k = 0; k < 3; ++k) {
            vec3 normal = -(u_normal_matrix * g[k]);  // down the gradient: out of the object
            if (dot(normal, normal) < 1e-20) normal = face;  // flat gradient: the face's normal
            out_position = p[k];
            out_normal = mesh_normal_encode(normal);  // normalised there; zero: +z
            EmitVertex();
        }
        EndPrimitive();
    }
}
#endif
