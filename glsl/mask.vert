#version 430 core
// Marks the cells the integrate pass will read: the STENCIL^3 sampling cells
// of every alive particle (common.glsl). One draw per slice group; a particle
// takes part if one of its stencil's slices is in the group, and covers its
// stencil's columns and rows with a STENCIL-pixel point centred on them.
// mask.frag writes depth 0 there; the colour and force passes then test
// against it.
#include "common.glsl"
#include "state.glsl"

uniform int u_group;

out gl_PerVertex {
    vec4 gl_Position;
    float gl_PointSize;
    float gl_ClipDistance[1];
};

void main() {
    vec4 position = texelFetch(u_position, state_texel(gl_VertexID), 0);
    Stencil t = stencil_at(position.xyz);
    bool in_group = t.base.z <= 4 * u_group + 3 && t.base.z + STENCIL - 1 >= 4 * u_group;
    gl_ClipDistance[0] = (is_alive(position) && in_group) ? 1.0 : -1.0;
    vec2 centre = vec2(t.base.xy) + 0.5 * float(STENCIL);
    // (clamped: rounding must not push a centre on the edge out of the clip volume)
    gl_Position = vec4(clamp(centre / vec2(u_grid.xy) * 2.0 - 1.0, -1.0, 1.0), -1.0, 1.0);  // depth 0
    gl_PointSize = float(STENCIL);
}
