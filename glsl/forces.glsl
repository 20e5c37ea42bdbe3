// The per-particle terms of CONVENTIONS.md: sample the fields at P_i, take
// out the particle's own interpolated splat if asked, add the parts that are
// not separable (viscosity's -mu v_i F.w, the surface force's normalisation).
//
// Macros: SPLIT_PRESSURE, FORCE_SPLIT, HAS_SURFACE_TENSION, SELF_CORRECTION, HAS_WALLS, WALL_NO_SLIP, WALL_SKIN_FRICTION, HAS_VISCOSITY, WALL_SOLID
#include "density_field.glsl"

uniform sampler2D u_force0;
uniform sampler2D u_force1;
uniform sampler2D u_force2;
uniform sampler2D u_force3;
#if defined(SPLIT_PRESSURE)
// the pressure weights A (force_terms.glsl): f_p = S_F.xyz - p_i S_A(P_i)
uniform sampler2D u_weight0;
uniform sampler2D u_weight1;
uniform sampler2D u_weight2;
uniform sampler2D u_weight3;
#endif
#if defined(FORCE_SPLIT)
// evaluate(): the viscosity part in its own field, the pressure part in u_force*
uniform sampler2D u_visc0;
uniform sampler2D u_visc1;
uniform sampler2D u_visc2;
uniform sampler2D u_visc3;
#endif
#if defined(HAS_SURFACE_TENSION)
uniform sampler2D u_color0;
uniform sampler2D u_color1;
uniform sampler2D u_color2;
uniform sampler2D u_color3;
uniform float u_surface_tension;
uniform float u_surface_threshold;
#endif
#if defined(WALL_SOLID)
// the solid pass's field S (solid.frag): the solid cells' pressure, -S(P_i) per unit mass
uniform sampler2D u_solid0;
uniform sampler2D u_solid1;
uniform sampler2D u_solid2;
uniform sampler2D u_solid3;
#endif
uniform vec3 u_gravity;
#if defined(WALL_SKIN_FRICTION)
uniform float u_skin_friction;
#endif

struct Forces {
    float density;
    vec3 pressure;     // f_p (with FORCE_SPLIT), else f_p + f_v^sep
    vec3 viscosity;    // f_v (with FORCE_SPLIT), else -mu v_i F.w only
    vec3 surface;
    vec3 acceleration;
};

// The sampled force field with the pressure form applied: in the split form F
// holds no p(x_c) and f_p = S_F.xyz - p_i S_A(P_i).
vec4 sampled_force(vec3 p, float pressure_i) {
    vec4 F = sample_field(u_force0, u_force1, u_force2, u_force3, p);
#if defined(SPLIT_PRESSURE)
    F.xyz -= pressure_i * sample_field(u_weight0, u_weight1, u_weight2, u_weight3, p).xyz;
#endif
    return F;
}

// The pressure at a stencil cell as the particle's own splat carried it: p_i in
// the split form, else p(x_c).
float own_splat_pressure(ivec3 cell, float pressure_i) {
#if defined(SPLIT_PRESSURE)
    return pressure_i;
#else
    return pressure_of(density_at_cell(cell));
#endif
}

// Take out the particle's own splat as the sampler saw it; the exact self terms
// of f_p and n are zero, that of lapl c is m/rho_i lapl W_poly6(0).
void remove_own_splat(vec3 p, float rho, float pressure_i, inout vec4 F, inout vec4 C) {
    Stencil t = stencil_at(p);
    float m_rho = u_mass / rho;
    for (int k = 0; k < STENCIL; ++k)           // unrolled, as particle_density's
        for (int j = 0; j < STENCIL; ++j)
            for (int i = 0; i < STENCIL; ++i) {
                ivec3 cell = stencil_cell_at(t, ivec3(i, j, k));
                float w = t.wx[i] * t.wy[j] * t.wz[k];
                vec3 r = cell_center(cell) - p;
                float r2 = dot(r, r);
                F.xyz += w * (m_rho * pair_pressure(own_splat_pressure(cell, pressure_i), pressure_i, r2))
                       * grad_pressure(r, sqrt(r2));
                C -= w * m_rho * vec4(grad_poly6(r, r2), lapl_poly6(r2));
            }
    C.w += m_rho * lapl_poly6(0.0);
}

vec4 sampled_color(vec3 p) {
#if defined(HAS_SURFACE_TENSION)
    return sample_field(u_color0, u_color1, u_color2, u_color3, p);
#else
    return vec4(0.0);
#endif
}

// The walls' G (xyz) and L_w (w) at the particle; zero without walls.
vec4 sampled_wall(vec3 p) {
#if defined(HAS_WALLS)
    return sample_wall(p);
#else
    return vec4(0.0);
#endif
}

// The walls' pressure per unit volume: -(p_i / rho_i) G(P_i), G = grad D_w (the box's
// half with WALL_SOLID, glsph/model/walls.py), and with WALL_SOLID the solid cells'
// push -rho_i S(P_i).
vec3 wall_pressure(vec3 p, float rho, float pressure_i, vec3 G) {
    vec3 f = -(pressure_i / rho) * G;     // G is 0 without walls
#if defined(WALL_SOLID)
    f -= rho * sample_field(u_solid0, u_solid1, u_solid2, u_solid3, p).xyz;
#endif
    return f;
}

// -mu v_i (F.w [+ L_w with no-slip walls]), or with a skin friction the walls'
// -rho_i c_f A_w |v_i| v_i in L_w's place, plus, in evaluate()'s split, the
// viscosity part of F sampled from its own field.
vec3 viscosity_force(vec3 p, vec3 v, float rho, float weights, float wall_weights) {
    vec3 f = vec3(0.0);
#if defined(HAS_VISCOSITY)
#if defined(WALL_NO_SLIP) && !defined(WALL_SKIN_FRICTION)
    weights += wall_weights;     // no-slip walls: liquid at rest, -mu v_i L_w
#endif
    f = -u_viscosity * v * weights;
#endif
#if defined(WALL_SKIN_FRICTION)
    // wall_weights = A_w; the cubic sampling's overshoot below 0 is no push
    f -= (u_skin_friction * rho * max(wall_weights, 0.0) * length(v)) * v;
#endif
#if defined(FORCE_SPLIT)
    f += sample_field(u_visc0, u_visc1, u_visc2, u_visc3, p).xyz;
#endif
    return f;
}

vec3 surface_force(vec4 C) {
#if defined(HAS_SURFACE_TENSION)
    float n_len = length(C.xyz);
    if (n_len > u_surface_threshold)
        return (-u_surface_tension * C.w / n_len) * C.xyz;
#endif
    return vec3(0.0);
}

// rho: the particle's density from the particle density pass
Forces particle_forces(vec3 p, vec3 v, float rho) {
    Forces f;
    f.density = rho;
    float pressure_i = pressure_of(rho);
    vec4 F = sampled_force(p, pressure_i);
    vec4 C = sampled_color(p);
#if defined(SELF_CORRECTION)
    remove_own_splat(p, rho, pressure_i, F, C);
#endif
    vec4 wall = sampled_wall(p);
    f.pressure = F.xyz + wall_pressure(p, rho, pressure_i, wall.xyz);
    f.viscosity = viscosity_force(p, v, rho, F.w, wall.w);
    f.surface = surface_force(C);
    f.acceleration = (f.pressure + f.viscosity + f.surface) / rho + u_gravity;
    return f;
}
