// The cell a splat fragment stands for: x, y from its pixel in the tile, and
// the four slices of the group, one per attachment.

uniform int u_group;
uniform int u_slices_per_group;
uniform ivec2 u_tile_origin;  // lower-left texel of tile u_group

flat in vec3 v_center;
flat in float v_reach2;

// r = x_c - P_j for the four cells under this fragment, and the in-plane part
// of |r|^2. A fragment outside the kernel's cut with the group's nearest slice
// touches no slice of the group: the caller discards it.
struct SplatCells {
    ivec2 pixel;
    ivec2 cell_xy;
    vec2 rxy;
    float rz[4];
    float r2xy;
};

// z of slice s of this group minus the particle's z
float slice_dz(int s) {
    return (float(u_slices_per_group * u_group + s - u_margin) + 0.5) * u_dx - v_center.z;
}

SplatCells splat_cells() {
    SplatCells s;
    s.pixel = ivec2(gl_FragCoord.xy);
    s.cell_xy = s.pixel - u_tile_origin;
    s.rxy = (vec2(s.cell_xy - u_margin) + 0.5) * u_dx - v_center.xy;
    s.r2xy = dot(s.rxy, s.rxy);
    for (int a = 0; a < 4; ++a)
        s.rz[a] = slice_dz(a);
    return s;
}

bool outside_reach(SplatCells s) {
    return s.r2xy >= v_reach2;
}
