#version 430 core
// Surface style, pass 4: shade the smoothed liquid surface over the scene already drawn.
// Normals come from the eye positions of neighbouring pixels (the smaller of the two
// one-sided differences, so silhouettes do not bend the normal); Schlick's Fresnel
// mixes a sky reflection with the body colour; the thickness sets how much of the
// background shows through (Beer-Lambert with one absorption coefficient, so plain
// ONE, ONE_MINUS_SRC_ALPHA blending applies it).
#include "render_common.glsl"

uniform sampler2D distances;    // smoothed eye distance, 0 = no liquid
uniform sampler2D thickness;
uniform vec3 water_color;
uniform float absorption;       // per world unit of thickness
uniform vec3 sky_horizon;
uniform vec3 sky_zenith;

out vec4 color;

vec3 eye_position(ivec2 px, float z) {
    vec2 ndc = (vec2(px) + 0.5) / viewport_size * 2.0 - 1.0;
    return vec3(ndc.x * z / projection[0][0], ndc.y * z / projection[1][1], -z);
}

// The tangent along `step`: the one-sided difference towards the closer neighbour.
vec3 tangent(ivec2 px, vec3 p, ivec2 step) {
    ivec2 size = textureSize(distances, 0);
    ivec2 a = clamp(px + step, ivec2(0), size - 1), b = clamp(px - step, ivec2(0), size - 1);
    float za = texelFetch(distances, a, 0).r, zb = texelFetch(distances, b, 0).r;
    vec3 forward = za > 0.0 ? eye_position(a, za) - p : vec3(0.0);
    vec3 backward = zb > 0.0 ? p - eye_position(b, zb) : vec3(0.0);
    if (za <= 0.0) return backward;
    if (zb <= 0.0) return forward;
    return abs(forward.z) < abs(backward.z) ? forward : backward;
}

void main() {
    ivec2 px = ivec2(gl_FragCoord.xy);
    float z = texelFetch(distances, px, 0).r;
    if (z <= 0.0) discard;
    vec3 p = eye_position(px, z);
    vec3 n = cross(tangent(px, p, ivec2(1, 0)), tangent(px, p, ivec2(0, 1)));
    n = dot(n, n) > 0.0 ? normalize(n) : vec3(0.0, 0.0, 1.0);   // a lone pixel faces the camera
    vec3 to_eye = normalize(-p);
    float facing = max(dot(n, to_eye), 0.0);
    float fresnel = 0.02 + 0.98 * pow(1.0 - facing, 5.0);
    vec3 reflected = transpose(mat3(view)) * reflect(-to_eye, n);   // to world space: sky is world-up
    vec3 sky = mix(sky_horizon, sky_zenith, clamp(reflected.y, 0.0, 1.0));
    float transmitted = exp(-absorption * texelFetch(thickness, px, 0).r);
    vec3 body = shade(water_color, n, p);
    vec3 rgb = (1.0 - fresnel) * (1.0 - transmitted) * body + fresnel * sky;
    color = vec4(rgb, 1.0 - (1.0 - fresnel) * transmitted);
    gl_FragDepth = window_depth(p);
}
