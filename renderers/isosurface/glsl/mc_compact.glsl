// Marching cubes, compaction pass (full grid, blocks of 2x2x2 cells): the index of every
// active cell (one with triangles), in block order, captured by transform feedback into a
// buffer the count pass sized (active cells <= triangles). Rasterizer off.
#define WALK_BLOCKS
#include "mc_cell.glsl"

#if defined VERTEX_SHADER
void main() {
    walk_block();
}

#elif defined GEOMETRY_SHADER
layout(points) in;
layout(points, max_vertices = 8) out;

in Block {
    flat ivec3 cell0;
    flat uvec2 cases;
} block[];

flat out uint out_cell;

void main() {
    uvec2 cases = block[0].cases;
    if (cases == uvec2(0u)) return;
    for (int k = 0; k < 8; ++k) {
        if (triangle_count(block_case(cases, k)) == 0) continue;
        gl_Position = vec4(0.0, 0.0, 0.0, 1.0);
        out_cell = uint(cell_index(block[0].cell0 + corner_offset(k)));
        EmitVertex();
        EndPrimitive();
    }
}
#endif
