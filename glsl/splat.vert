#version 430 core
// One point sprite per particle, drawn once per slice group (four slices).
// The two clip distances drop a particle whose kernel sphere reaches none of
// the group's slices; a particle not alive is dropped the same way.
#include "common.glsl"
#include "state.glsl"
#if !defined(PASS_DENSITY)
#include "density_field.glsl"
#endif

uniform int u_group;          // slice group g: slices 4g .. 4g+3
uniform vec3 u_domain;        // (Lx, Ly, Lz)
uniform float u_point_size;   // 2h/dx + 1 guard pixel

out gl_PerVertex {
    vec4 gl_Position;
    float gl_PointSize;
    float gl_ClipDistance[2];
};

flat out vec3 v_center;       // P_j
#if !defined(PASS_DENSITY)
flat out float v_mass_over_rho;   // m / rho_j
flat out float v_pressure;        // p_j
flat out vec3 v_velocity;         // v_j
#endif

void main() {
    ivec2 texel = state_texel(gl_VertexID);
    vec4 position = texelFetch(u_position, texel, 0);
    v_center = position.xyz;

    float z_first = (float(4 * u_group) + 0.5) * u_dx;
    float z_last = (float(4 * u_group) + 3.5) * u_dx;
    gl_ClipDistance[0] = is_alive(position) ? (position.z + u_h) - z_first : -1.0;
    gl_ClipDistance[1] = z_last - (position.z - u_h);

    // A point whose centre leaves the clip volume is dropped whole, so the
    // centre is kept on the domain even if rounding pushes it a hair outside.
    vec2 ndc = clamp(position.xy / u_domain.xy * 2.0 - 1.0, -1.0, 1.0);
    gl_Position = vec4(ndc, 0.0, 1.0);
    gl_PointSize = u_point_size;

#if !defined(PASS_DENSITY)
    float rho = particle_density(position.xyz);
    v_mass_over_rho = u_mass / rho;
    v_pressure = pressure_of(rho);
    v_velocity = texelFetch(u_velocity, texel, 0).xyz;
#endif
}
