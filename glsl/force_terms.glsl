// The force field's summand of particle j at the fragment's cells:
//   xyz: -m (p(x_c) + p_j)/(2 rho_j) grad W_spiky + mu m v_j/rho_j lapl W_visc
//   w:    m/rho_j lapl W_visc
// FORCE_PRESSURE_ONLY / FORCE_VISCOSITY_ONLY split xyz for sim.evaluate().
// Shared by force.frag and color_force.frag; needs v_mass_over_rho declared.

flat in float v_pressure;
flat in vec3 v_velocity;

vec4 force_term(SplatCells s, int a, float cell_density) {
    vec3 r = vec3(s.rxy, s.rz[a]);
    float len = sqrt(s.r2xy + s.rz[a] * s.rz[a]);
    vec3 f = vec3(0.0);
#if defined(HAS_VISCOSITY)
    float visc = v_mass_over_rho * lapl_visc(len);
#else
    float visc = 0.0;   // no viscosity: F.w is never read
#endif
#if !defined(FORCE_VISCOSITY_ONLY)
    f -= (0.5 * v_mass_over_rho * (pressure_of(cell_density) + v_pressure)) * grad_spiky(r, len);
#endif
#if !defined(FORCE_PRESSURE_ONLY) && defined(HAS_VISCOSITY)
    f += (u_viscosity * visc) * v_velocity;
#endif
    return vec4(f, visc);
}
