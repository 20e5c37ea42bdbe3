#version 430 core
// Particle style: a shaded, depth-correct sphere coloured by speed or density.
#include "render_common.glsl"
#include "render_sphere.glsl"

uniform float radius;

flat in vec3 center_eye;
flat in float color_value;
out vec4 color;

void main() {
    vec3 normal, eye;
    sphere_fragment(center_eye, radius, normal, eye);
    color = vec4(shade(colormap_lookup(color_value), normal, eye), 1.0);
    gl_FragDepth = window_depth(eye);
}
