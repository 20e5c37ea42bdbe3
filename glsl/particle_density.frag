#version 430 core
// Particle density pass, one fragment per particle texel: rho_j = S_D(P_j)
// (with its own splat made exact, density_field.glsl), once per step. The
// splats of the colour and force passes and the integrate pass read it
// (u_particle_density) instead of sampling the density field again in every
// slice group's draw.
// (it reads no macro of its own: those of its includes)
#include "common.glsl"
#include "state.glsl"
#include "density_field.glsl"

layout(location = 0) out float out_density;

void main() {
    vec4 position = texelFetch(u_position, ivec2(gl_FragCoord.xy), 0);
    out_density = is_alive(position) ? particle_density(position.xyz) : 0.0;
}
