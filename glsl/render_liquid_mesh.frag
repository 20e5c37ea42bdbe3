#version 430 core
// Mesh style: the extracted liquid surface (glsph/mesh, drawn by glsph/render/mesh.py)
// shaded as the screen-space surface is: Schlick's Fresnel mixes a sky reflection
// with the lit body colour. The mesh is closed, so it is drawn opaque and
// depth-written; the glass drawn afterwards sorts with it.
// Reads: render_common.glsl's camera, light and shading uniforms; water_color,
// sky_horizon, sky_zenith.
#include "render_common.glsl"

uniform vec3 water_color;
uniform vec3 sky_horizon;
uniform vec3 sky_zenith;

in vec3 world_position;
in vec3 eye_position;
in vec3 eye_normal;

out vec4 color;

void main() {
    vec3 n = normalize(eye_normal);
    vec3 to_eye = normalize(-eye_position);
    float facing = max(dot(n, to_eye), 0.0);
    float fresnel = 0.02 + 0.98 * pow(1.0 - facing, 5.0);
    vec3 reflected = transpose(mat3(view)) * reflect(-to_eye, n);   // to world space: sky is world-up
    vec3 sky = mix(sky_horizon, sky_zenith, clamp(reflected.y, 0.0, 1.0));
    color = vec4(mix(shade(water_color, n, eye_position), sky, fresnel), 1.0);
}
