// Marching cubes: what the count, compaction and extraction programs share.
//
// The two full-grid passes (mc_count.glsl, mc_compact.glsl) walk the grid in blocks of
// 2x2x2 cells, one point per block and no vertex buffer (gl_VertexID -> block, x fastest):
// 27 texel fetches classify 8 cells (64 one cell at a time), and the geometry shader runs
// once per block, which is what a GPU without geometry hardware (llvmpipe) pays for most.
// The extraction pass (mc_extract.glsl) visits only the active cells the compaction wrote.
// Every pass classifies with the same texel values and the same comparison (v > iso), so the
// count is exact. Cell order, case bits and corner numbering as renderers/isosurface/reference.py.
//
// Defines: VOLUME_UINT (the volume is R8UI/R16UI: exact integers; else R16F/R32F);
// WALK_BLOCKS (set by the full-grid passes before the #include: the block walk).

#if defined VOLUME_UINT
uniform usampler3D u_volume;  // voxel values, data units; texelFetch only (integer: NEAREST)
#else
uniform sampler3D u_volume;
#endif
uniform usampler2D u_table;  // tables.py: row = case; col 0 = triangles, then edges a + 8 b
uniform float u_iso;         // iso-value, data units (float32)
uniform int u_stride;        // grid stride in voxels: 1, 2, 3, 4
uniform ivec3 u_cells;       // cells per axis at this stride

ivec3 corner_offset(int c) {
    return ivec3(c & 1, (c >> 1) & 1, (c >> 2) & 1);
}

float voxel(ivec3 p) {
    return float(texelFetch(u_volume, p, 0).r);
}

// Out-of-grid neighbours (gradients at the border) repeat the edge voxel: one-sided differences.
float voxel_clamped(ivec3 p) {
    return voxel(clamp(p, ivec3(0), textureSize(u_volume, 0) - 1));
}

int triangle_count(int cube) {
    return int(texelFetch(u_table, ivec2(0, cube), 0).r);
}

int table_edge(int cube, int k) {
    return int(texelFetch(u_table, ivec2(1 + k, cube), 0).r);
}

int cell_index(ivec3 c) {
    return c.x + u_cells.x * (c.y + u_cells.y * c.z);
}

ivec3 cell_of_index(int id) {
    return ivec3(id % u_cells.x, (id / u_cells.x) % u_cells.y, id / (u_cells.x * u_cells.y));
}

// Case (byte k) of cell k of a block: cells' case bytes packed 4 to a uint.
int block_case(uvec2 cases, int k) {
    return int(((k < 4 ? cases.x : cases.y) >> uint(8 * (k & 3))) & 255u);
}

// World box (centre +- half size) of a cell: |A| times the half extent, for any affine.
void cell_box(ivec3 c, mat4 affine, out vec3 lo, out vec3 hi) {
    float h = 0.5 * float(u_stride);
    vec3 centre = (affine * vec4(vec3(c * u_stride) + h, 1.0)).xyz;
    mat3 m = mat3(affine);
    vec3 half_size = (abs(m[0]) + abs(m[1]) + abs(m[2])) * h;
    lo = centre - half_size;
    hi = centre + half_size;
}

#if defined VERTEX_SHADER && defined WALK_BLOCKS
uniform ivec3 u_blocks;  // blocks of 2x2x2 cells per axis (full-grid passes)

out Block {
    flat ivec3 cell0;  // first cell of the block
    flat uvec2 cases;  // 8 case bytes; 0 for cells outside the grid
} block;

void walk_block() {
    int id = gl_VertexID;
    ivec3 b = ivec3(id % u_blocks.x, (id / u_blocks.x) % u_blocks.y, id / (u_blocks.x * u_blocks.y));
    ivec3 cell0 = 2 * b;
    float v[27];
    for (int z = 0; z < 3; ++z)
        for (int y = 0; y < 3; ++y)
            for (int x = 0; x < 3; ++x)
                v[x + 3 * y + 9 * z] = voxel_clamped((cell0 + ivec3(x, y, z)) * u_stride);
    uvec2 cases = uvec2(0u);
    for (int k = 0; k < 8; ++k) {
        ivec3 d = corner_offset(k);
        if (any(greaterThanEqual(cell0 + d, u_cells))) continue;
        uint cube = 0u;
        for (int j = 0; j < 8; ++j) {
            ivec3 q = d + corner_offset(j);
            if (v[q.x + 3 * q.y + 9 * q.z] > u_iso) cube |= 1u << uint(j);
        }
        if (k < 4) cases.x |= cube << uint(8 * k);
        else cases.y |= cube << uint(8 * (k - 4));
    }
    block.cell0 = cell0;
    block.cases = cases;
}
#endif
