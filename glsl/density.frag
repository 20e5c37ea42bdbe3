#version 430 core
// Density pass: D(x_c) += m W_poly6(|x_c - P_j|) for the group's four slices.
#include "common.glsl"
#include "splat_fragment.glsl"

layout(location = 0) out float out_slice0;
layout(location = 1) out float out_slice1;
layout(location = 2) out float out_slice2;
layout(location = 3) out float out_slice3;

void main() {
    SplatCells s = splat_cells();
    if (s.r2xy >= u_h2)
        discard;  // adds zero to all four slices: skip the blend
    out_slice0 = u_mass * w_poly6(s.r2xy + s.rz[0] * s.rz[0]);
    out_slice1 = u_mass * w_poly6(s.r2xy + s.rz[1] * s.rz[1]);
    out_slice2 = u_mass * w_poly6(s.r2xy + s.rz[2] * s.rz[2]);
    out_slice3 = u_mass * w_poly6(s.r2xy + s.rz[3] * s.rz[3]);
}
