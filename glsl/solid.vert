#version 430 core
// One point sprite per solid cell (wall_force = "solid"), drawn once per slice
// group: the cell as frozen liquid of mass M whose pressure energy M u(D) pushes
// the liquid off the wall (glsph/model/walls.py). A cell the liquid does not
// reach (its density is D_w alone) or that has no pressure is dropped.
// Macros: (none of its own: the sprite's and the density field's)
#include "common.glsl"
#include "sprite.glsl"
#include "density_field.glsl"

uniform sampler2D u_solid_cells;  // texel (id % width, id / width): cell (i, j, k), w = D_w there
uniform int u_solid_width;
uniform float u_solid_mass;       // M = rho_0 dx^3: frozen liquid at rest

flat out float v_weight;          // w_c = M p(D) / D^2

void main() {
    vec4 c = texelFetch(u_solid_cells, ivec2(gl_VertexID % u_solid_width, gl_VertexID / u_solid_width), 0);
    ivec3 cell = ivec3(c.xyz);
    float D = density_at_cell(cell);
    // D_w is stored rounded as the density field holds it: equal means no liquid here
    v_weight = D > c.w ? u_solid_mass * pressure_of(D) / (D * D) : 0.0;
    place_sprite(cell_center(cell), v_weight != 0.0);
}
