#version 430 core
// Surface field splat (glsph/mesh/field.py), vertex stage: one point sprite
// per particle slot, drawn once per group of 16 slices of the surface grid.
// Self-contained: it reads only its own uniforms, so the simulation's shared
// GLSL can change without touching the mesh export.
// Uniforms: u_position, u_state_width (particle state, CONVENTIONS.md layout),
// u_origin, u_cell, u_grid (the surface grid), u_radius_cells (kernel support
// in cells), u_group (slices 16 u_group .. 16 u_group + 15), u_volume (m / rho_0).
// Macros: DENSITY_VOLUME (each particle's volume is m / rho_j, from u_mass and
// u_velocity's w, instead of m / rho_0)

uniform sampler2D u_position;
uniform int u_state_width;
uniform vec3 u_origin;          // world position of the grid's lower corner
uniform float u_cell;           // cell edge
uniform ivec3 u_grid;           // (nx, ny, nz)
uniform float u_radius_cells;   // kernel support r_s / cell
uniform int u_group;
uniform float u_volume;
#if defined(DENSITY_VOLUME)
uniform sampler2D u_velocity;
uniform float u_mass;
#endif

out gl_PerVertex {
    vec4 gl_Position;
    float gl_PointSize;
    float gl_ClipDistance[2];
};

flat out vec3 v_center;     // the particle in grid units: cell i's centre is at i + 0.5
flat out float v_reach2;    // squared in-plane reach (cells) at the group's nearest slice
flat out float v_volume;    // V_j

void main() {
    ivec2 texel = ivec2(gl_VertexID % u_state_width, gl_VertexID / u_state_width);
    vec4 position = texelFetch(u_position, texel, 0);
    v_volume = u_volume;
#if defined(DENSITY_VOLUME)
    float rho = texelFetch(u_velocity, texel, 0).w;
    if (rho > 0.0)              // 0 in a particle emitted by the step that wrote this state
        v_volume = u_mass / rho;
#endif
    vec3 c = (position.xyz - u_origin) / u_cell;
    float r = u_radius_cells;
    float z_first = float(16 * u_group) + 0.5;
    float z_last = float(16 * u_group + 15) + 0.5;
    // a particle not alive, or whose kernel reaches none of the 16 slices, is clipped
    gl_ClipDistance[0] = position.w > 0.5 ? (c.z + r) - z_first : -1.0;
    gl_ClipDistance[1] = z_last - (c.z - r);
    float dz = max(max(z_first - c.z, c.z - z_last), 0.0);
    v_reach2 = max(r * r - dz * dz, 0.0);
    v_center = c;
    // the grid has a margin around every alive particle, so the clamp only guards rounding
    gl_Position = vec4(clamp(c.xy / vec2(u_grid.xy) * 2.0 - 1.0, -1.0, 1.0), 0.0, 1.0);
    gl_PointSize = 2.0 * sqrt(v_reach2) + 1.0;     // the kernel's cut, plus a guard pixel
}
