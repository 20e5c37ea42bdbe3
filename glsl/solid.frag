#version 430 core
// Solid pass: S(x_c) += w_s grad W(x_c - x_s), W the density kernel, at the fragment's
// four slices (glsph/reference/solid.py); a particle feels -S(P_i) per unit mass.
// Macros: MASK_CELLS, DENSITY_WENDLAND
#include "common.glsl"
#include "splat_fragment.glsl"
#if defined(MASK_CELLS)
// Cells nobody reads fail the depth test against the mask before shading.
layout(early_fragment_tests) in;
#endif
flat in float v_weight;

layout(location = 0) out vec4 out_slice0;
layout(location = 1) out vec4 out_slice1;
layout(location = 2) out vec4 out_slice2;
layout(location = 3) out vec4 out_slice3;

vec4 solid_term(SplatCells s, int a) {
    vec3 r = vec3(s.rxy, s.rz[a]);
    return vec4(v_weight * grad_density(r, dot(r, r)), 0.0);
}

void main() {
    SplatCells s = splat_cells();
    if (outside_reach(s))
        discard;
    out_slice0 = solid_term(s, 0);
    out_slice1 = solid_term(s, 1);
    out_slice2 = solid_term(s, 2);
    out_slice3 = solid_term(s, 3);
}
