#version 430 core
// The wall reach pass (glsph/passes/wall_reach.py), in the block map: one depth
// texel per block of solid cells, face f's t x t blocks in rows f t .. f t + t - 1.
// Marking (u_testing false): a particle within h of face u_face, in a cell its
// reach map marks, writes depth 0 at the blocks holding a cell within h of it
// along the face, with four vertices, one per corner of that span of blocks.
// Every other particle is clipped.
// Testing: one point at depth 0.5 on the texel of block u_block_texel.
// Macros: (none)
#include "common.glsl"
#include "state.glsl"

uniform vec3 u_domain;
uniform bool u_testing;
uniform int u_face;              // 0 x-, 1 x+, 2 y-, 3 y+, 4 z-, 5 z+
uniform ivec2 u_block_texel;     // testing: (tile u, face t + tile v)
uniform sampler2D u_reach_map;   // face f's in-plane field cell (u, v) at texel (u, f n + v)
uniform int u_reach_size;        // n, the field grid's largest edge
uniform int u_block_cells;       // a block's edge in cells
uniform int u_tiles;             // t, blocks along a face's edge

out gl_PerVertex {
    vec4 gl_Position;
    float gl_PointSize;
};

vec4 at_texel(vec2 texel, float z) {
    return vec4(texel / vec2(u_tiles, 6 * u_tiles) * 2.0 - 1.0, z, 1.0);
}

void main() {
    gl_PointSize = 1.0;
    if (u_testing) {
        gl_Position = at_texel(vec2(u_block_texel) + 0.5, 0.0);
        return;
    }
    vec4 position = texelFetch(u_position, state_texel(gl_VertexID / 4), 0);
    int axis = u_face / 2;
    float depth = u_face % 2 == 0 ? position[axis] : u_domain[axis] - position[axis];
    ivec3 cell = clamp(ivec3(floor(position.xyz / u_dx)) + u_margin, ivec3(0), u_grid - 1);
    ivec2 uv = axis == 0 ? cell.yz : (axis == 1 ? cell.xz : cell.xy);
    vec2 along = axis == 0 ? position.yz : (axis == 1 ? position.xz : position.xy);
    bool near = texelFetch(u_reach_map, ivec2(uv.x, u_face * u_reach_size + uv.y), 0).r > 0.5;
    bool reaches = is_alive(position) && near && depth < u_h;
    // the tiles of the cells whose centres lie within h along the face (glsph.model.reach.tile_span)
    vec2 u = along / u_dx + float(u_margin) - 0.5;
    vec2 lo = clamp(floor((u - u_h / u_dx) / float(u_block_cells)), 0.0, float(u_tiles - 1));
    vec2 hi = clamp(floor((u + u_h / u_dx) / float(u_block_cells)), 0.0, float(u_tiles - 1));
    // this vertex's corner of the spans (a span is one or two tiles: a block is at least 2h wide)
    int corner = gl_VertexID % 4;
    vec2 tile = vec2((corner & 1) != 0 ? hi.x : lo.x, (corner & 2) != 0 ? hi.y : lo.y);
    vec2 texel = tile + vec2(0.5, 0.5 + float(u_face * u_tiles));
    // a point whose centre is outside the clip volume is dropped whole
    gl_Position = reaches ? at_texel(texel, -1.0) : vec4(2.0, 0.0, 0.0, 1.0);
}
