#version 430 core
// Floor and obstacle meshes: world-space triangles with normals.
#include "render_common.glsl"

in vec3 in_position;
in vec3 in_normal;

out vec3 world_position;
out vec3 eye_position;
out vec3 eye_normal;

void main() {
    vec4 eye = view * vec4(in_position, 1.0);
    world_position = in_position;
    eye_position = eye.xyz;
    eye_normal = mat3(view) * in_normal;   // the view matrix is a rotation plus a translation
    gl_Position = projection * eye;
}
