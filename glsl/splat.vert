#version 430 core
// One point sprite per particle, drawn once per slice group (sprite.glsl); a
// particle not alive is dropped.
// Macros: PASS_DENSITY (the density pass: no density read)
#include "common.glsl"
#include "state.glsl"
#include "sprite.glsl"
#if !defined(PASS_DENSITY)
#include "density_field.glsl"
flat out float v_mass_over_rho;   // m / rho_j
flat out float v_pressure;        // p_j
flat out vec3 v_velocity;         // v_j
#endif

void main() {
    ivec2 texel = state_texel(gl_VertexID);
    vec4 position = texelFetch(u_position, texel, 0);
    place_sprite(position.xyz, is_alive(position));

#if !defined(PASS_DENSITY)
    float rho = particle_density_of(texel);
    v_mass_over_rho = u_mass / rho;
    v_pressure = pressure_of(rho);
    v_velocity = texelFetch(u_velocity, texel, 0).xyz;
#endif
}
