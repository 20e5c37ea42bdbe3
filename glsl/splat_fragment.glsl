// The cell a splat fragment stands for: x, y from its pixel in the tile, and
// the four slices of the group, one per attachment.

uniform int u_group;
uniform ivec2 u_tile_origin;  // lower-left texel of tile u_group

flat in vec3 v_center;

// r = x_c - P_j for the four cells under this fragment, and the in-plane part
// of |r|^2 (a fragment farther than h in the plane touches no slice).
struct SplatCells {
    ivec2 pixel;
    vec2 rxy;
    float rz[4];
    float r2xy;
};

SplatCells splat_cells() {
    SplatCells s;
    s.pixel = ivec2(gl_FragCoord.xy);
    ivec2 cell_xy = s.pixel - u_tile_origin;
    s.rxy = (vec2(cell_xy) + 0.5) * u_dx - v_center.xy;
    s.r2xy = dot(s.rxy, s.rxy);
    for (int a = 0; a < 4; ++a)
        s.rz[a] = (float(4 * u_group + a) + 0.5) * u_dx - v_center.z;
    return s;
}
