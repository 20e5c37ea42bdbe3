// Particle state textures: particle id p is texel (p % width, p / width).
// position.w is the alive flag, velocity.w the density of the last step.

uniform sampler2D u_position;
uniform sampler2D u_velocity;
uniform int u_state_width;

ivec2 state_texel(int id) {
    return ivec2(id % u_state_width, id / u_state_width);
}

bool is_alive(vec4 position) {
    return position.w > 0.5;
}
