// Fragment stages of the point-sprite passes (needs render_common.glsl first).

// The point of a sphere impostor under this fragment of its point sprite. The sprite is
// screen-aligned, so the sphere is treated as locally orthographic: exact at the centre
// of the view, a sub-pixel error at the edges for particle-sized spheres. Discards the
// sprite's corners; gives the eye-space normal and position.
void sphere_fragment(vec3 center_eye, float radius, out vec3 normal, out vec3 eye) {
    vec2 xy = gl_PointCoord * 2.0 - 1.0;
    xy.y = -xy.y;                 // gl_PointCoord has its origin at the upper left
    float r2 = dot(xy, xy);
    if (r2 > 1.0) discard;
    normal = vec3(xy, sqrt(1.0 - r2));
    eye = center_eye + radius * normal;
}
