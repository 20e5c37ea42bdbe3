#version 430 core
// Density pass: D(x_c) += m W(|x_c - P_j|), W the density kernel as splatted (w_splat, common.glsl).
// Unpacked: the group's four slices, one per attachment (R float).
// PACKED_DENSITY: sixteen slices, four per attachment in its four channels.
// Macros: PACKED_DENSITY, DENSITY_WENDLAND, SPLAT_FILTER
#include "common.glsl"
#include "splat_fragment.glsl"

#if defined(PACKED_DENSITY)
layout(location = 0) out vec4 out_slice0;
layout(location = 1) out vec4 out_slice1;
layout(location = 2) out vec4 out_slice2;
layout(location = 3) out vec4 out_slice3;

vec4 four_slices(SplatCells s, int first) {
    vec4 dz = vec4(slice_dz(first), slice_dz(first + 1), slice_dz(first + 2), slice_dz(first + 3));
#if defined(SPLAT_FILTER)
    return u_mass * w_splat4(vec4(s.r2xy) + dz * dz);
#elif defined(DENSITY_WENDLAND)
    // w_wendland (common.glsl) for four slices at once, as poly6's below
    vec4 q = min(sqrt(vec4(s.r2xy) + dz * dz) * u_inv_h, 1.0);
    vec4 d = 1.0 - q;
    return (u_mass * u_wendland) * d * d * d * d * (1.0 + 4.0 * q);
#else
    vec4 d = max(vec4(u_h2 - s.r2xy) - dz * dz, 0.0);
    return (u_mass * u_poly6) * d * d * d;
#endif
}
#else
layout(location = 0) out float out_slice0;
layout(location = 1) out float out_slice1;
layout(location = 2) out float out_slice2;
layout(location = 3) out float out_slice3;
#endif

void main() {
    SplatCells s = splat_cells();
    if (outside_reach(s))
        discard;  // adds zero to every slice: skip the blend
#if defined(PACKED_DENSITY)
    out_slice0 = four_slices(s, 0);
    out_slice1 = four_slices(s, 4);
    out_slice2 = four_slices(s, 8);
    out_slice3 = four_slices(s, 12);
#else
    out_slice0 = u_mass * w_splat(s.r2xy + s.rz[0] * s.rz[0]);
    out_slice1 = u_mass * w_splat(s.r2xy + s.rz[1] * s.rz[1]);
    out_slice2 = u_mass * w_splat(s.r2xy + s.rz[2] * s.rz[2]);
    out_slice3 = u_mass * w_splat(s.r2xy + s.rz[3] * s.rz[3]);
#endif
}
