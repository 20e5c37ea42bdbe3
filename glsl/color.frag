#version 430 core
// Colour pass: C(x_c) += m/rho_j (grad W_poly6, lapl W_poly6), four slices.
// Macros: MASK_CELLS
#include "common.glsl"
#include "splat_fragment.glsl"
#if defined(MASK_CELLS)
// Cells nobody reads fail the depth test against the mask before shading.
layout(early_fragment_tests) in;
#endif
#include "color_terms.glsl"

layout(location = 0) out vec4 out_slice0;
layout(location = 1) out vec4 out_slice1;
layout(location = 2) out vec4 out_slice2;
layout(location = 3) out vec4 out_slice3;

void main() {
    SplatCells s = splat_cells();
    if (outside_reach(s))
        discard;
    out_slice0 = color_term(s, 0);
    out_slice1 = color_term(s, 1);
    out_slice2 = color_term(s, 2);
    out_slice3 = color_term(s, 3);
}
