#version 430 core
// Colour and force passes fused: both depend only on the density field, so
// one draw writes both, eight attachments (colour 0-3, force 4-7), sharing
// the vertex work, the rasterisation and the distances. Not with
// SPLIT_PRESSURE: the pressure weights would need four more attachments.
// Macros: MASK_CELLS
#include "common.glsl"
#include "splat_fragment.glsl"
#if defined(MASK_CELLS)
// Cells nobody reads fail the depth test against the mask before shading.
layout(early_fragment_tests) in;
#endif
#include "density_field.glsl"
#include "color_terms.glsl"
#include "force_terms.glsl"

layout(location = 0) out vec4 out_color0;
layout(location = 1) out vec4 out_color1;
layout(location = 2) out vec4 out_color2;
layout(location = 3) out vec4 out_color3;
layout(location = 4) out vec4 out_force0;
layout(location = 5) out vec4 out_force1;
layout(location = 6) out vec4 out_force2;
layout(location = 7) out vec4 out_force3;

void main() {
    SplatCells s = splat_cells();
    if (outside_reach(s))
        discard;
    out_color0 = color_term(s, 0);
    out_color1 = color_term(s, 1);
    out_color2 = color_term(s, 2);
    out_color3 = color_term(s, 3);
    vec4 p = cell_pressures(s);
    out_force0 = force_term(s, 0, p.x);
    out_force1 = force_term(s, 1, p.y);
    out_force2 = force_term(s, 2, p.z);
    out_force3 = force_term(s, 3, p.w);
}
