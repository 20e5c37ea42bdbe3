#version 430 core
// Surface style, pass 1: the nearest sphere surface per pixel as a positive eye distance
// (0 = no liquid), depth-tested so only the front layer survives.
#include "render_common.glsl"
#include "render_sphere.glsl"

uniform float radius;

flat in vec3 center_eye;
out float eye_distance;     // not "distance": that would hide the built-in function

void main() {
    vec3 normal, eye;
    sphere_fragment(center_eye, radius, normal, eye);
    eye_distance = -eye.z;
    gl_FragDepth = window_depth(eye);
}
