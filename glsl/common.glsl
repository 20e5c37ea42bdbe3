// Shared by every simulation pass: Müller's kernels, the slice-atlas
// addressing and trilinear sampling (CONVENTIONS.md). Constants arrive as
// uniforms computed once on the CPU (glsph/kernels.py, glsph/passes.py).

uniform float u_h;             // kernel radius
uniform float u_h2;            // h^2
uniform float u_poly6;         // 315 / (64 pi h^9)
uniform float u_poly6_grad;    // -945 / (32 pi h^9)
uniform float u_poly6_lapl;    // -945 / (32 pi h^9)
uniform float u_spiky_grad;    // -45 / (pi h^6)
uniform float u_visc_lapl;     // 45 / (pi h^6)
uniform float u_mass;
uniform float u_rest_density;
uniform float u_gas_constant;
uniform float u_viscosity;

uniform float u_dx;            // cell edge
uniform ivec3 u_grid;          // (nx, ny, nz)
uniform int u_tile_cols;       // tiles per atlas row
uniform vec2 u_atlas_size;     // atlas texture size in texels

float w_poly6(float r2) {
    float d = max(u_h2 - r2, 0.0);
    return u_poly6 * d * d * d;
}

vec3 grad_poly6(vec3 r, float r2) {
    float d = max(u_h2 - r2, 0.0);
    return (u_poly6_grad * d * d) * r;
}

float lapl_poly6(float r2) {
    float d = max(u_h2 - r2, 0.0);
    return u_poly6_lapl * d * (3.0 * u_h2 - 7.0 * r2);
}

// The spiky gradient has no direction at r = 0: it is defined as 0 there.
vec3 grad_spiky(vec3 r, float len) {
    float d = max(u_h - len, 0.0);
    return len > 0.0 ? (u_spiky_grad * d * d / len) * r : vec3(0.0);
}

float lapl_visc(float len) {
    return u_visc_lapl * max(u_h - len, 0.0);
}

// p = k (rho - rho_0); with CLAMP_PRESSURE negative pressures are cut to 0,
// which keeps Müller's large-kernel free surface from collapsing under the
// suction of its kernel deficiency (see Params.clamp_pressure).
float pressure_of(float density) {
#if defined(CLAMP_PRESSURE)
    return u_gas_constant * max(density - u_rest_density, 0.0);
#else
    return u_gas_constant * (density - u_rest_density);
#endif
}

// ---- atlas addressing: slice k is attachment k % 4, tile k / 4 ----

ivec2 tile_origin(int tile) {
    return ivec2(tile % u_tile_cols, tile / u_tile_cols) * u_grid.xy;
}

vec3 cell_center(ivec3 cell) {
    return (vec3(cell) + 0.5) * u_dx;
}

// Picks the attachment with a branch: indexing a sampler array with a
// non-uniform index is undefined in GLSL.
vec4 atlas_fetch(sampler2D a0, sampler2D a1, sampler2D a2, sampler2D a3, ivec3 cell) {
    ivec2 texel = tile_origin(cell.z >> 2) + cell.xy;
    int a = cell.z & 3;
    if (a == 0) return texelFetch(a0, texel, 0);
    if (a == 1) return texelFetch(a1, texel, 0);
    if (a == 2) return texelFetch(a2, texel, 0);
    return texelFetch(a3, texel, 0);
}

// ---- trilinear sampling on cell centres, indices clamped to the grid ----

struct Trilinear {
    ivec3 i0;
    ivec3 i1;
    vec3 f;
};

Trilinear trilinear_at(vec3 p) {
    vec3 u = p / u_dx - 0.5;
    vec3 fl = floor(u);
    ivec3 i = ivec3(fl);
    Trilinear t;
    t.f = u - fl;
    t.i0 = clamp(i, ivec3(0), u_grid - 1);
    t.i1 = clamp(i + 1, ivec3(0), u_grid - 1);
    return t;
}

ivec3 corner_cell(Trilinear t, int c) {
    return ivec3((c & 1) != 0 ? t.i1.x : t.i0.x,
                 (c & 2) != 0 ? t.i1.y : t.i0.y,
                 (c & 4) != 0 ? t.i1.z : t.i0.z);
}

float corner_weight(Trilinear t, int c) {
    vec3 w = vec3((c & 1) != 0 ? t.f.x : 1.0 - t.f.x,
                  (c & 2) != 0 ? t.f.y : 1.0 - t.f.y,
                  (c & 4) != 0 ? t.f.z : 1.0 - t.f.z);
    return w.x * w.y * w.z;
}

vec4 sample_exact(sampler2D a0, sampler2D a1, sampler2D a2, sampler2D a3, vec3 p) {
    Trilinear t = trilinear_at(p);
    vec4 s = vec4(0.0);
    for (int c = 0; c < 8; ++c)
        s += corner_weight(t, c) * atlas_fetch(a0, a1, a2, a3, corner_cell(t, c));
    return s;
}

// Bilinear filtering by the texture unit inside one slice; clamped half a
// texel inside the tile so that neighbouring tiles never bleed in.
vec4 sample_slice_hw(sampler2D a0, sampler2D a1, sampler2D a2, sampler2D a3, int k, vec2 xy) {
    vec2 texel = vec2(tile_origin(k >> 2)) + clamp(xy / u_dx, vec2(0.5), vec2(u_grid.xy) - 0.5);
    vec2 uv = texel / u_atlas_size;
    int a = k & 3;
    if (a == 0) return textureLod(a0, uv, 0.0);
    if (a == 1) return textureLod(a1, uv, 0.0);
    if (a == 2) return textureLod(a2, uv, 0.0);
    return textureLod(a3, uv, 0.0);
}

vec4 sample_hardware(sampler2D a0, sampler2D a1, sampler2D a2, sampler2D a3, vec3 p) {
    Trilinear t = trilinear_at(p);
    vec4 s0 = sample_slice_hw(a0, a1, a2, a3, t.i0.z, p.xy);
    vec4 s1 = sample_slice_hw(a0, a1, a2, a3, t.i1.z, p.xy);
    return mix(s0, s1, t.f.z);
}

vec4 sample_field(sampler2D a0, sampler2D a1, sampler2D a2, sampler2D a3, vec3 p) {
#if defined(SAMPLING_HARDWARE)
    return sample_hardware(a0, a1, a2, a3, p);
#else
    return sample_exact(a0, a1, a2, a3, p);
#endif
}
