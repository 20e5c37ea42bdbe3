#version 430 core
// Force pass: F(x_c) += the summand of force_terms.glsl, four slices. Without
// SPLIT_PRESSURE p(x_c) is the density field's value at the fragment's own
// cells; with it, the pressure weights A go to attachments 4-7 instead and
// the density field is not read at all.
// Macros: MASK_CELLS, SPLIT_PRESSURE, FORCE_VISCOSITY_ONLY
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
#if defined(SPLIT_PRESSURE) && !defined(FORCE_VISCOSITY_ONLY)
layout(location = 4) out vec4 out_weight0;
layout(location = 5) out vec4 out_weight1;
layout(location = 6) out vec4 out_weight2;
layout(location = 7) out vec4 out_weight3;
#endif

void main() {
    SplatCells s = splat_cells();
    if (outside_reach(s))
        discard;
    vec4 p = cell_pressures(s);
    out_slice0 = force_term(s, 0, p.x);
    out_slice1 = force_term(s, 1, p.y);
    out_slice2 = force_term(s, 2, p.z);
    out_slice3 = force_term(s, 3, p.w);
#if defined(SPLIT_PRESSURE) && !defined(FORCE_VISCOSITY_ONLY)
    out_weight0 = pressure_weight(s, 0);
    out_weight1 = pressure_weight(s, 1);
    out_weight2 = pressure_weight(s, 2);
    out_weight3 = pressure_weight(s, 3);
#endif
}
