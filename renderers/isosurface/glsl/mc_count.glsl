// Marching cubes, count pass (full grid, blocks of 2x2x2 cells): one bare point per triangle
// the extraction will emit, so GL_PRIMITIVES_GENERATED is its exact triangle count.
// Rasterizer off: nothing but the query.
#define WALK_BLOCKS
#include "mc_cell.glsl"

#if defined VERTEX_SHADER
void main() {
    walk_block();
}

#elif defined GEOMETRY_SHADER
layout(points) in;
layout(points, max_vertices = BLOCK_MAX_TRIANGLES) out;

in Block {
    flat ivec3 cell0;
    flat uvec2 cases;
} block[];

void main() {
    uvec2 cases = block[0].cases;
    if (cases == uvec2(0u)) return;
    for (int k = 0; k < 8; ++k) {
        int n = triangle_count(block_case(cases, k));
        for (int t = 0; t < n; ++t) {
            gl_Position = vec4(0.0, 0.0, 0.0, 1.0);
            EmitVertex();
            EndPrimitive();
        }
    }
}
#endif
