#version 430 core
// Surface field splat (glsph/mesh/field.py), fragment stage: adds one
// particle's smoothed indicator V W(|x_c - P|) to the 16 slices of its group,
// packed four slices per RGBA texel (slice 16 g + 4 a + c is channel c of
// attachment a). W is the poly6 shape with support r_s, normalised to unit
// integral: W = 315 / (64 pi r_s^3) (1 - q^2)^3, q = |x_c - P| / r_s.
// Uniforms: u_group, u_tile_origin (lower-left texel of the group's tile),
// u_weight (315 / (64 pi r_s^3)), u_inv_radius2 (1 / r_s^2 in cells^-2).

uniform int u_group;
uniform ivec2 u_tile_origin;
uniform float u_weight;
uniform float u_inv_radius2;

flat in vec3 v_center;
flat in float v_reach2;
flat in float v_volume;

layout(location = 0) out vec4 out_slices0;
layout(location = 1) out vec4 out_slices1;
layout(location = 2) out vec4 out_slices2;
layout(location = 3) out vec4 out_slices3;

vec4 four_slices(float r2xy, int first) {
    vec4 dz = vec4(float(first), float(first + 1), float(first + 2), float(first + 3)) + 0.5 - v_center.z;
    vec4 d = max(1.0 - (r2xy + dz * dz) * u_inv_radius2, 0.0);
    return (u_weight * v_volume) * d * d * d;
}

void main() {
    vec2 rxy = (gl_FragCoord.xy - vec2(u_tile_origin)) - v_center.xy;
    float r2xy = dot(rxy, rxy);
    if (r2xy >= v_reach2)
        discard;    // zero in every slice of the group: skip the blend
    int first = 16 * u_group;
    out_slices0 = four_slices(r2xy, first);
    out_slices1 = four_slices(r2xy, first + 4);
    out_slices2 = four_slices(r2xy, first + 8);
    out_slices3 = four_slices(r2xy, first + 12);
}
