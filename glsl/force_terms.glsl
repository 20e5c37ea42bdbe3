// The force field's summand of particle j at the fragment's cells:
//   xyz: -m ((p_c + p_j)/2 + p_r(r))/rho_j grad W_p + mu m v_j/rho_j lapl W_visc
//   w:    m/rho_j lapl W_visc
// p_r(r) is the pair pressure's short-range part (common.glsl's pair_pressure).
// p_c is p(x_c), the pressure at the cell; with SPLIT_PRESSURE it is 0 and
// the particle's own p_i joins at the particle instead, through the pressure
// weights A = m/(2 rho_j) grad W_p (pressure_weight below).
// FORCE_PRESSURE_ONLY / FORCE_VISCOSITY_ONLY split xyz for sim.evaluate().
// W_p is the pressure kernel (common.glsl's grad_pressure).
// Used by force.frag; needs v_mass_over_rho declared.
// Macros: SPLIT_PRESSURE, HAS_VISCOSITY, FORCE_PRESSURE_ONLY, FORCE_VISCOSITY_ONLY

flat in float v_pressure;
flat in vec3 v_velocity;

vec4 force_term(SplatCells s, int a, float cell_pressure) {
    vec3 r = vec3(s.rxy, s.rz[a]);
    float len = sqrt(s.r2xy + s.rz[a] * s.rz[a]);
    vec3 f = vec3(0.0);
#if defined(HAS_VISCOSITY)
    float visc = v_mass_over_rho * lapl_visc(len);
#else
    float visc = 0.0;   // no viscosity: F.w is never read
#endif
#if !defined(FORCE_VISCOSITY_ONLY)
    f -= (v_mass_over_rho * pair_pressure(cell_pressure, v_pressure, len * len)) * grad_pressure(r, len);
#endif
#if !defined(FORCE_PRESSURE_ONLY) && defined(HAS_VISCOSITY)
    f += (u_viscosity * visc) * v_velocity;
#endif
    return vec4(f, visc);
}

#if defined(SPLIT_PRESSURE)
vec4 pressure_weight(SplatCells s, int a) {
    vec3 r = vec3(s.rxy, s.rz[a]);
    return vec4((0.5 * v_mass_over_rho) * grad_pressure(r, sqrt(s.r2xy + s.rz[a] * s.rz[a])), 0.0);
}
#endif

// p(x_c) for the group's four slices at this fragment, as force_term takes it.
vec4 cell_pressures(SplatCells s) {
#if defined(SPLIT_PRESSURE)
    return vec4(0.0);
#else
    vec4 d = density_group(s.cell_xy, u_group);
    return vec4(pressure_of(d.x), pressure_of(d.y), pressure_of(d.z), pressure_of(d.w));
#endif
}
