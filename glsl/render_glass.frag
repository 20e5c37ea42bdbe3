#version 430 core
// Obstacles as tinted glass: faint where the wall faces the camera, denser at grazing
// angles, so the outline of the cup reads while the liquid inside stays visible.
#include "render_common.glsl"

uniform vec3 glass_color;
uniform vec2 glass_alpha;       // opacity facing the camera, opacity at grazing angles

in vec3 world_position;
in vec3 eye_position;
in vec3 eye_normal;
out vec4 color;

void main() {
    vec3 n = normalize(eye_normal) * (gl_FrontFacing ? 1.0 : -1.0);
    float facing = abs(dot(n, normalize(-eye_position)));
    float alpha = mix(glass_alpha.y, glass_alpha.x, facing);
    color = vec4(shade(glass_color, n, eye_position), alpha);
}
