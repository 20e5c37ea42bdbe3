// Placing one point sprite for slice group u_group (four slices, or sixteen for
// the packed density): the two clip distances drop a sprite whose kernel sphere
// reaches none of the group's slices, or one not drawn at all. Shared by the
// particles' splats (splat.vert) and the solid cells' (solid.vert).
// Macros: SIZED_SPRITES

uniform int u_group;              // slice group g: slices S g .. S g + S - 1
uniform int u_slices_per_group;   // S: 4, or 16 for the packed density field
uniform float u_point_size;       // 2h/dx + 1 guard pixel

out gl_PerVertex {
    vec4 gl_Position;
    float gl_PointSize;
    float gl_ClipDistance[2];
};

flat out vec3 v_center;       // the sprite's centre: P_j, or the solid cell's x_c
flat out float v_reach2;      // squared radius of the kernel's cut with the group's nearest slice

void place_sprite(vec3 center, bool drawn) {
    v_center = center;
    float z_first = (float(u_slices_per_group * u_group - u_margin) + 0.5) * u_dx;
    float z_last = (float(u_slices_per_group * (u_group + 1) - u_margin) - 0.5) * u_dx;
    gl_ClipDistance[0] = drawn ? (center.z + u_h) - z_first : -1.0;
    gl_ClipDistance[1] = z_last - (center.z - u_h);

    // A point whose centre leaves the clip volume is dropped whole, so the
    // centre is kept on the domain even if rounding pushes it a hair outside.
    // (the viewport is the group's tile: the field grid, margin included)
    vec2 ndc = clamp((center.xy / u_dx + float(u_margin)) / vec2(u_grid.xy) * 2.0 - 1.0, -1.0, 1.0);
    gl_Position = vec4(ndc, 0.0, 1.0);
#if defined(SIZED_SPRITES)
    // The sprite reaches the group only through the circle where its kernel
    // sphere cuts the nearest slice: a sprite of that circle covers every cell
    // with a non-zero term (plus the guard pixel against rounding).
    float dz = max(max(z_first - center.z, center.z - z_last), 0.0);
    v_reach2 = max(u_h2 - dz * dz, 0.0);
    gl_PointSize = 2.0 * sqrt(v_reach2) / u_dx + 1.0;
#else
    v_reach2 = u_h2;
    gl_PointSize = u_point_size;
#endif
}
