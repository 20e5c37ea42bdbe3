#version 430 core
// Health check, first reduction level: each fragment sums up a 2 x 2 block of
// particle texels. The state is only read; nothing here changes the step.
//   out_extremes = (max speed, max |dv|/dt, max rho/rho_0, min rho/rho_0 of the alive)
//   out_counts   = (non-finite particles, particles outside the box, first bad id, alive)
#include "state.glsl"

uniform sampler2D u_prev_velocity;   // velocity of the state before the last step
uniform int u_count;
uniform ivec2 u_state_size;
uniform vec3 u_domain;
uniform float u_rest_density;
uniform float u_dt;
uniform bool u_has_previous;

layout(location = 0) out vec4 out_extremes;
layout(location = 1) out vec4 out_counts;

const float NONE = 1.0e30;

bool finite3(vec3 a) {
    return !any(isnan(a)) && !any(isinf(a));
}

void main() {
    vec4 extremes = vec4(0.0, 0.0, 0.0, NONE);
    vec4 counts = vec4(0.0, 0.0, NONE, 0.0);
    ivec2 base = 2 * ivec2(gl_FragCoord.xy);
    for (int k = 0; k < 4; ++k) {
        ivec2 texel = base + ivec2(k & 1, k >> 1);
        int id = texel.y * u_state_width + texel.x;
        if (texel.x >= u_state_size.x || texel.y >= u_state_size.y || id >= u_count)
            continue;
        vec4 position = texelFetch(u_position, texel, 0);
        if (!is_alive(position))
            continue;
        vec4 velocity = texelFetch(u_velocity, texel, 0);
        bool finite = finite3(position.xyz) && finite3(velocity.xyz) && !isnan(velocity.w) && !isinf(velocity.w);
        bool outside = any(lessThan(position.xyz, vec3(0.0))) || any(greaterThan(position.xyz, u_domain));
        counts.x += finite ? 0.0 : 1.0;
        counts.y += (finite && outside) ? 1.0 : 0.0;
        counts.w += 1.0;
        if (!finite || outside) {
            counts.z = min(counts.z, float(id));
            continue;
        }
        float ratio = velocity.w / u_rest_density;
        extremes.x = max(extremes.x, length(velocity.xyz));
        if (u_has_previous)
            extremes.y = max(extremes.y, length(velocity.xyz - texelFetch(u_prev_velocity, texel, 0).xyz) / u_dt);
        extremes.z = max(extremes.z, ratio);
        if (velocity.w > 0.0)          // 0: emitted in the last step, no density yet
            extremes.w = min(extremes.w, ratio);
    }
    out_extremes = extremes;
    out_counts = counts;
}
