// The whole G-buffer texel in one RG32UI (gb_texel, 8 B/px): one texelFetch per neighbour for the
// passes that walk the G-buffer (hatching's ring, SSAO's disc), where two targets (R32F depth +
// RGBA8 normal) cost two. An integer target, not uintBitsToFloat into a float one: a float
// target need not keep every bit pattern (NaNs), a uint one does.
//   r: the linear view depth (mm; 0 = background) as float bits; GB_HALF (IllustrativeRenderer(
//      position_bits=16), the precision trade-off) rounds it to float16's precision first: same
//      bytes, 16 bits.
//   g: the view-space normal on the octahedron (Cigolle et al. 2014), 12 bits per coordinate in
//      bits 0..11 and 12..23: steps of 2/4095, < 0.06 degrees, finer than the SSAO and crease
//      tests see; bits 24..31: the object id as a signed byte (two's complement): 1..MAX_OBJECTS
//      for surfaces, -1..-3 for the slice faces, 0 for the background (the clear value 0 decodes
//      to depth 0, id 0).
// The numpy twin is renderers/illustrative/gbuffer.py: keep the two in step.
#ifndef GB_HALF
#define GB_HALF 0
#endif

vec2 gb_octahedral(vec3 n) {
    n /= abs(n.x) + abs(n.y) + abs(n.z);
    vec2 e = n.xy;
    if (n.z < 0.0) {
        e = (1.0 - abs(e.yx)) * vec2(e.x >= 0.0 ? 1.0 : -1.0, e.y >= 0.0 ? 1.0 : -1.0);
    }
    return e;
}

// n: unit normal; id: integer object id in -128..127 -> the g word.
uint gb_pack_normal(vec3 n, float id) {
    uvec2 q = uvec2(round(clamp(gb_octahedral(n) * 0.5 + 0.5, 0.0, 1.0) * 4095.0));
    uint code = uint(int(round(id)) & 255);
    return q.x | (q.y << 12u) | (code << 24u);
}

// The g word -> the object id alone (an exact integer; cheaper than the whole unpack).
float gb_id(uint g) {
    int id = int(g >> 24u);
    return float(id > 127 ? id - 256 : id);
}

// The g word -> xyz: the normal's direction on the octahedron (length 1/sqrt(3)..1, not
// normalised: for tests that only compare directions), w: the object id.
vec4 gb_octahedron(uint g) {
    vec2 e = vec2(float(g & 4095u), float((g >> 12u) & 4095u)) * (2.0 / 4095.0) - 1.0;
    vec3 n = vec3(e, 1.0 - abs(e.x) - abs(e.y));
    float fold = max(-n.z, 0.0);
    n.xy += vec2(n.x >= 0.0 ? -fold : fold, n.y >= 0.0 ? -fold : fold);
    return vec4(n, gb_id(g));
}

// The g word -> xyz: the unit normal, w: the object id (an exact integer, so ids compare with ==).
vec4 gb_unpack_normal(uint g) {
    vec4 n = gb_octahedron(g);
    return vec4(normalize(n.xyz), n.w);
}

// The texel a G-buffer writer stores: depth (mm), unit normal, object id.
uvec2 gb_pack(float depth, vec3 n, float id) {
    uint bits = floatBitsToUint(depth);
#if GB_HALF
    // float16's 10 mantissa bits, rounded toward zero as llvmpipe's R16F store does (measured: the
    // same values as the R16F target this replaced; packHalf2x16 is GLSL 4.20, we are 3.30);
    // depths lie in float16's normal range (near plane > 6.1e-5 mm, far < 65504 mm)
    bits &= ~0x1FFFu;
#endif
    return uvec2(bits, gb_pack_normal(n, id));
}

// The view depth (mm; 0: background) of a texel.
float gb_depth(uvec2 texel) {
    return uintBitsToFloat(texel.x);
}
