// Headlight shading for the plain shaded renderer: the light sits at the eye, so the part of a
// surface facing the viewer is brightest and the silhouette darkest (shape reads at any angle).
// Two-sided: marching-cubes normals may point in or out depending on the volume.
uniform float u_ambient;
uniform float u_diffuse;
uniform float u_specular;
uniform float u_shininess;

vec3 headlight(vec3 base, vec3 normal_view, vec3 position_view) {
    vec3 to_eye = normalize(-position_view);
    vec3 n = normalize(normal_view);
    float ndl = dot(n, to_eye);
    if (ndl < 0.0) {
        ndl = -ndl;
    }
    float spec = u_specular * pow(ndl, u_shininess);   // half vector == to_eye for a headlight
    return base * (u_ambient + u_diffuse * ndl) + vec3(spec);
}
