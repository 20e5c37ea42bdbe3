#version 430 core
// The floor: a checkerboard of `tile`-sized squares that fades into the background far
// from the domain, so the liquid's position and scale read at a glance.
#include "render_common.glsl"

uniform float tile;             // world units
uniform vec3 floor_light;
uniform vec3 floor_dark;
uniform vec3 background;
uniform vec2 fade_center;       // (x, z)
uniform vec2 fade_radii;        // full colour inside .x, background beyond .y

in vec3 world_position;
in vec3 eye_position;
in vec3 eye_normal;
out vec4 color;

void main() {
    ivec2 cell = ivec2(floor(world_position.xz / tile));
    vec3 albedo = ((cell.x + cell.y) & 1) == 0 ? floor_light : floor_dark;
    vec3 rgb = shade(albedo, normalize(eye_normal), eye_position);
    float fade = smoothstep(fade_radii.x, fade_radii.y, length(world_position.xz - fade_center));
    color = vec4(mix(rgb, background, fade), 1.0);
}
