#version 430 core
// Surface style, pass 2: liquid thickness along the view ray, summed additively over all
// spheres (the chord through each one, scaled to the particle's volume), for the
// absorption term of the shading.
#include "render_common.glsl"
#include "render_sphere.glsl"

uniform float radius;
uniform float volume_scale;     // particle volume / sphere volume: the splats sum to liquid depth

flat in vec3 center_eye;
out float thickness;

void main() {
    vec3 normal, eye;
    sphere_fragment(center_eye, radius, normal, eye);
    thickness = volume_scale * 2.0 * radius * normal.z;
}
