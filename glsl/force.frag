#version 430 core
// Force pass: F(x_c) += the summand of force_terms.glsl, four slices.
// p(x_c) is the density field's value at the fragment's own cells.
#include "common.glsl"
#include "splat_fragment.glsl"
#if defined(MASK_CELLS)
// Cells nobody reads fail the depth test against the mask before shading.
layout(early_fragment_tests) in;
#endif
#include "density_field.glsl"
flat in float v_mass_over_rho;
#include "force_terms.glsl"

layout(location = 0) out vec4 out_slice0;
layout(location = 1) out vec4 out_slice1;
layout(location = 2) out vec4 out_slice2;
layout(location = 3) out vec4 out_slice3;

void main() {
    SplatCells s = splat_cells();
    if (outside_reach(s))
        discard;
    vec4 cell_density = density_group(s.cell_xy, u_group);
    out_slice0 = force_term(s, 0, cell_density.x);
    out_slice1 = force_term(s, 1, cell_density.y);
    out_slice2 = force_term(s, 2, cell_density.z);
    out_slice3 = force_term(s, 3, cell_density.w);
}
