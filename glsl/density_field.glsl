// Reading the density field: at a particle (rho_j, optionally with its own
// splat's interpolation error removed) and at a cell (for p(P)).

uniform sampler2D u_density0;
uniform sampler2D u_density1;
uniform sampler2D u_density2;
uniform sampler2D u_density3;

float density_at_cell(ivec3 cell) {
    return atlas_fetch(u_density0, u_density1, u_density2, u_density3, cell).r;
}

// rho_i = S_D(P_i); with SELF_CORRECTION the interpolated own splat is
// replaced by its exact value m W(0) (DESIGN.md section 2).
float particle_density(vec3 p) {
    float rho = sample_field(u_density0, u_density1, u_density2, u_density3, p).r;
#if defined(SELF_CORRECTION)
    Trilinear t = trilinear_at(p);
    float own = 0.0;
    for (int c = 0; c < 8; ++c) {
        vec3 r = cell_center(corner_cell(t, c)) - p;
        own += corner_weight(t, c) * w_poly6(dot(r, r));
    }
    rho += u_mass * (w_poly6(0.0) - own);
#endif
    return rho;
}
