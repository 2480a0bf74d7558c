// The G-buffer's normal + object id in one RGBA8 texel (gb_normal, 4 B/px instead of RGBA16F's 8).
// Why this layout: the view-space normal is a unit vector, 2 numbers on the octahedron
// (Cigolle et al. 2014), here 12 bits each (r, g = the high 8 bits, a = the two low nibbles):
// steps of 2/4095 on the octahedron, < 0.06 degrees, finer than the SSAO and crease tests see
// (float16 xyz gave ~0.03 degrees). b = the object id as a signed byte (two's complement):
// 1..MAX_OBJECTS for surfaces, -1..-3 for the slice faces, 0 for the background (the clear value
// 0 decodes to id 0). The numpy twin is renderers/illustrative/gbuffer.py: keep the two in step.

vec2 gb_octahedral(vec3 n) {
    n /= abs(n.x) + abs(n.y) + abs(n.z);
    vec2 e = n.xy;
    if (n.z < 0.0) {
        e = (1.0 - abs(e.yx)) * vec2(e.x >= 0.0 ? 1.0 : -1.0, e.y >= 0.0 ? 1.0 : -1.0);
    }
    return e;
}

// n: unit normal; id: integer object id in -128..127.
vec4 gb_pack_normal(vec3 n, float id) {
    uvec2 q = uvec2(round(clamp(gb_octahedral(n) * 0.5 + 0.5, 0.0, 1.0) * 4095.0));
    uint code = uint(int(round(id)) & 255);
    uint low = ((q.x & 15u) << 4u) | (q.y & 15u);
    return vec4(float(q.x >> 4u), float(q.y >> 4u), float(code), float(low)) / 255.0;
}

// xyz: the unit normal, w: the object id (an exact integer, so ids compare with ==).
vec4 gb_unpack_normal(vec4 texel) {
    uvec4 b = uvec4(round(texel * 255.0));
    vec2 e = vec2(float((b.x << 4u) | (b.w >> 4u)), float((b.y << 4u) | (b.w & 15u))) * (2.0 / 4095.0) - 1.0;
    vec3 n = vec3(e, 1.0 - abs(e.x) - abs(e.y));
    float fold = max(-n.z, 0.0);
    n.xy += vec2(n.x >= 0.0 ? -fold : fold, n.y >= 0.0 ? -fold : fold);
    int id = int(b.z);
    return vec4(normalize(n), float(id > 127 ? id - 256 : id));
}
