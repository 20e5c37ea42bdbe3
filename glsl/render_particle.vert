#version 430 core
// One point sprite per particle slot, fetched by gl_VertexID (no vertex buffers).
// Slots that are not alive are moved outside the clip volume, so they draw nothing.
#include "render_common.glsl"

uniform sampler2D positions;    // xyz, w = alive flag
uniform sampler2D velocities;   // xyz, w = particle density
uniform float radius;           // world-space sphere radius
uniform int color_quantity;     // 0: speed, 1: density
uniform vec2 color_range;       // value mapped to 0 and to 1 of the colour map

flat out vec3 center_eye;
flat out float color_value;     // already normalised to [0, 1]

void main() {
    vec4 p = fetch_particle(positions, gl_VertexID);
    if (p.w < 0.5) {
        gl_Position = vec4(2.0, 2.0, 2.0, 1.0);
        gl_PointSize = 1.0;
        return;
    }
    vec4 v = fetch_particle(velocities, gl_VertexID);
    vec4 eye = view * vec4(p.xyz, 1.0);
    center_eye = eye.xyz;
    gl_Position = projection * eye;
    gl_PointSize = 2.0 * radius * pixels_per_unit(-eye.z);
    float value = color_quantity == 0 ? length(v.xyz) : v.w;
    color_value = (value - color_range.x) / (color_range.y - color_range.x);
}
