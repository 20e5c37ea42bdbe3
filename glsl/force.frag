#version 430 core
// Force pass: F(x_c).xyz += -m (p(x_c) + p_j)/(2 rho_j) grad W_spiky + mu m v_j/rho_j lapl W_visc,
//             F(x_c).w   += m/rho_j lapl W_visc.
// p(x_c) is the density field's value at the fragment's own cells.
// FORCE_PRESSURE_ONLY / FORCE_VISCOSITY_ONLY split xyz for sim.evaluate().
#include "common.glsl"
#include "splat_fragment.glsl"
#include "density_field.glsl"

flat in float v_mass_over_rho;
flat in float v_pressure;
flat in vec3 v_velocity;

layout(location = 0) out vec4 out_slice0;
layout(location = 1) out vec4 out_slice1;
layout(location = 2) out vec4 out_slice2;
layout(location = 3) out vec4 out_slice3;

vec4 force_term(SplatCells s, int a, float cell_density) {
    vec3 r = vec3(s.rxy, s.rz[a]);
    float len = sqrt(s.r2xy + s.rz[a] * s.rz[a]);
    float visc = v_mass_over_rho * lapl_visc(len);
    vec3 f = vec3(0.0);
#if !defined(FORCE_VISCOSITY_ONLY)
    f -= (0.5 * v_mass_over_rho * (pressure_of(cell_density) + v_pressure)) * grad_spiky(r, len);
#endif
#if !defined(FORCE_PRESSURE_ONLY) && defined(HAS_VISCOSITY)
    f += (u_viscosity * visc) * v_velocity;
#endif
    return vec4(f, visc);
}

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
