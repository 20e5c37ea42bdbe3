#version 430 core
// Marks the cells the integrate pass will read: the 2 x 2 x 2 trilinear
// corners of every alive particle. One draw per slice group; a particle takes
// part if one of its two corner slices is in the group, and covers its two
// columns and rows with a 2-pixel point centred between them. mask.frag
// writes depth 0 there; the colour and force passes then test against it.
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
    Trilinear t = trilinear_at(position.xyz);
    bool in_group = (t.i0.z >> 2) == u_group || (t.i1.z >> 2) == u_group;
    gl_ClipDistance[0] = (is_alive(position) && in_group) ? 1.0 : -1.0;
    // unclamped lower corner + 1: the point's centre sits between the two cells
    vec2 corner = floor(position.xy / u_dx - 0.5) + 1.0;
    // (clamped: rounding must not push a centre on the edge out of the clip volume)
    gl_Position = vec4(clamp(corner / vec2(u_grid.xy) * 2.0 - 1.0, -1.0, 1.0), -1.0, 1.0);  // depth 0
    gl_PointSize = 2.0;
}
