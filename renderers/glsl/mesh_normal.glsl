// A mesh vertex's unit normal in one uint (layout "3f 1u": position float32 x3 + this code):
// octahedral (Cigolle et al. 2014), 2 x 16-bit snorm, bits 0..15 = x, 16..31 = y, two's
// complement; steps of 1/32767, < 0.005 degrees. The numpy twin is renderers/mesh_normal.py
// (why, and the zero vector): keep the two in step. GLSL 3.30: no packSnorm2x16 (4.20), no
// bitfieldExtract (4.00), so the sign extension is spelled out.
// One 16-bit two's-complement half -> -1..1.
float mesh_normal_snorm(uint bits) {
    return float(int(bits) - ((bits & 0x8000u) != 0u ? 65536 : 0)) / 32767.0;
}

vec3 mesh_normal_decode(uint code) {
    vec2 e = vec2(mesh_normal_snorm(code & 0xFFFFu), mesh_normal_snorm(code >> 16u));
    vec3 n = vec3(e, 1.0 - abs(e.x) - abs(e.y));
    float fold = max(-n.z, 0.0);
    n.xy += vec2(n.x >= 0.0 ? -fold : fold, n.y >= 0.0 ? -fold : fold);
    return normalize(n);
}

// n: any vector (normalised here; zero gives the code of +z).
uint mesh_normal_encode(vec3 n) {
    float l1 = abs(n.x) + abs(n.y) + abs(n.z);
    n = l1 > 0.0 ? n / l1 : vec3(0.0);
    vec2 e = n.xy;
    if (n.z < 0.0) {
        e = (1.0 - abs(e.yx)) * vec2(e.x >= 0.0 ? 1.0 : -1.0, e.y >= 0.0 ? 1.0 : -1.0);
    }
    ivec2 q = ivec2(round(clamp(e, -1.0, 1.0) * 32767.0));
    q += ivec2(lessThan(q, ivec2(0))) * 65536;  // two's complement in 16 bits, no int -> uint cast
    return uint(q.x) | (uint(q.y) << 16u);
}

