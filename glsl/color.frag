#version 430 core
// Colour pass: C(x_c) += m/rho_j (grad W_poly6, lapl W_poly6).
#include "common.glsl"
#include "splat_fragment.glsl"

flat in float v_mass_over_rho;

layout(location = 0) out vec4 out_slice0;
layout(location = 1) out vec4 out_slice1;
layout(location = 2) out vec4 out_slice2;
layout(location = 3) out vec4 out_slice3;

vec4 color_term(SplatCells s, int a) {
    vec3 r = vec3(s.rxy, s.rz[a]);
    float r2 = s.r2xy + s.rz[a] * s.rz[a];
    return v_mass_over_rho * vec4(grad_poly6(r, r2), lapl_poly6(r2)) * float(r2 < u_h2);
}

void main() {
    SplatCells s = splat_cells();
    if (outside_reach(s))
        discard;
    out_slice0 = color_term(s, 0);
    out_slice1 = color_term(s, 1);
    out_slice2 = color_term(s, 2);
    out_slice3 = color_term(s, 3);
}
