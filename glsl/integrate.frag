#version 430 core
// Integration pass, one fragment per particle texel: state set A -> set B.
// With EVALUATE it writes the per-particle terms instead (sim.evaluate()).
// Macros: EVALUATE, HAS_EMITTER, INTEGRATOR_VERLET
#include "common.glsl"
#include "state.glsl"
#include "forces.glsl"
#include "collide.glsl"

uniform float u_dt;
#if defined(INTEGRATOR_VERLET)
uniform sampler2D u_prev_position;
#endif
#if defined(HAS_EMITTER)
uniform sampler2D u_emit_time;
uniform float u_time_after;        // simulated time at the end of this step
#endif

#if defined(EVALUATE)
layout(location = 0) out vec4 out_pressure;      // xyz f_p, w rho_i
layout(location = 1) out vec4 out_viscosity;
layout(location = 2) out vec4 out_surface;
layout(location = 3) out vec4 out_acceleration;
#else
layout(location = 0) out vec4 out_position;
layout(location = 1) out vec4 out_velocity;      // w: rho_i of this step
#endif

void main() {
    ivec2 texel = ivec2(gl_FragCoord.xy);
    vec4 position = texelFetch(u_position, texel, 0);
    vec4 velocity = texelFetch(u_velocity, texel, 0);

#if defined(EVALUATE)
    if (!is_alive(position)) {
        out_pressure = out_viscosity = out_surface = out_acceleration = vec4(0.0);
        return;
    }
    Forces f = particle_forces(position.xyz, velocity.xyz, particle_density_of(texel));
    out_pressure = vec4(f.pressure, f.density);
    out_viscosity = vec4(f.viscosity, 0.0);
    out_surface = vec4(f.surface, 0.0);
    out_acceleration = vec4(f.acceleration, 0.0);
#else
    if (!is_alive(position)) {
#if defined(HAS_EMITTER)
        if (texelFetch(u_emit_time, texel, 0).r <= u_time_after)
            position.w = 1.0;   // born where the emitter placed it, moving next step
#endif
        out_position = position;
        out_velocity = vec4(velocity.xyz, 0.0);
        return;
    }
    Forces f = particle_forces(position.xyz, velocity.xyz, particle_density_of(texel));
    vec3 x = position.xyz;
#if defined(INTEGRATOR_VERLET)
    vec4 prev = texelFetch(u_prev_position, texel, 0);
    // No previous position yet (first step, or just emitted): start from v.
    vec3 x_prev = is_alive(prev) ? prev.xyz : x - u_dt * velocity.xyz;
    vec3 x_new = 2.0 * x - x_prev + (u_dt * u_dt) * f.acceleration;
    vec3 v_new = (x_new - x) / u_dt;
#else
    vec3 v_new = velocity.xyz + u_dt * f.acceleration;
    vec3 x_new = x + u_dt * v_new;
#endif
    collide(x_new, v_new);
    out_position = vec4(x_new, 1.0);
    out_velocity = vec4(v_new, f.density);
#endif
}
