// The colour field's summand of particle j at the fragment's cells:
// m/rho_j (grad W_poly6, lapl W_poly6). Used by color.frag.

flat in float v_mass_over_rho;

vec4 color_term(SplatCells s, int a) {
    vec3 r = vec3(s.rxy, s.rz[a]);
    float r2 = s.r2xy + s.rz[a] * s.rz[a];
    return v_mass_over_rho * vec4(grad_poly6(r, r2), lapl_poly6(r2));
}
