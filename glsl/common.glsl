// Shared by every simulation pass: Müller's kernels, the slice-atlas
// addressing and field sampling (CONVENTIONS.md). Constants arrive as
// uniforms computed once on the CPU (glsph/model/kernels.py, glsph/passes/pipeline.py).
//
// Macros: SAMPLING_CUBIC6, SAMPLING_CUBIC, SAMPLING_HARDWARE (sampling), PRESSURE_WENDLAND, PRESSURE_POLY6 (pressure_kernel)
// Macros: DENSITY_WENDLAND (density_kernel)
// Macros: SPLAT_FILTER (splat_filter), SPLAT_DEGREE (required with it: K's Chebyshev degree)
// Macros: CLAMP_PRESSURE (clamp_pressure), HAS_REPULSION (repulsion > 0); the stencil size is derived here, not injected

uniform float u_h;             // kernel radius
uniform float u_h2;            // h^2
uniform float u_inv_h;         // 1 / h
uniform float u_poly6;         // 315 / (64 pi h^9)
uniform float u_poly6_grad;    // -945 / (32 pi h^9)
uniform float u_poly6_lapl;    // -945 / (32 pi h^9)
uniform float u_spiky_grad;    // -45 / (pi h^6)
uniform float u_wendland;      // 21 / (2 pi h^3)
uniform float u_wendland_grad; // -210 / (pi h^5)
uniform float u_visc_lapl;     // 45 / (pi h^6)
uniform float u_mass;
uniform float u_rest_density;
uniform float u_gas_constant;
uniform float u_viscosity;

uniform float u_dx;            // cell edge
uniform ivec3 u_grid;          // the field grid: (nx, ny, nz) + 2 margin
uniform int u_margin;          // field cell c has its centre at (c - margin + 0.5) dx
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

// Wendland C2's gradient, -20 C/h^2 (1 - r/h)^3 r_vec: linear through r = 0,
// so the field it splats has no kink at a particle for the sampling to miss.
vec3 grad_wendland(vec3 r, float len) {
    float d = max(1.0 - len * u_inv_h, 0.0);
    return (u_wendland_grad * d * d * d) * r;
}

float w_wendland(float len) {
    float q = min(len * u_inv_h, 1.0);
    float d = 1.0 - q;
    return u_wendland * d * d * d * d * (1.0 + 4.0 * q);
}

// W and grad W of the density (Params.density_kernel): the density splat, the
// self correction and the solid's force, whose energy is the density's
float w_density(float r2) {
#if defined(DENSITY_WENDLAND)
    return w_wendland(sqrt(r2));
#else
    return w_poly6(r2);
#endif
}

// The density kernel as the density pass splats it: with SPLAT_FILTER the
// Chebyshev series K = sum_k c_k T_k(2q - 1), q = r / h < 1, of
// glsph/model/splat_filter.py, by Clenshaw's recurrence; else W itself
#if defined(SPLAT_FILTER)
uniform float u_splat_cheb[SPLAT_DEGREE + 1];

vec4 w_splat4(vec4 r2) {
    // four slices out of reach (most of a packed group's, at small h / dx) cost nothing
    if (all(greaterThanEqual(r2, vec4(u_h2))))
        return vec4(0.0);
    vec4 q = sqrt(r2) * u_inv_h;
    vec4 t = 2.0 * q - 1.0;
    vec4 b1 = vec4(0.0);
    vec4 b2 = vec4(0.0);
    for (int k = SPLAT_DEGREE; k >= 1; --k) {
        vec4 b0 = 2.0 * t * b1 - b2 + u_splat_cheb[k];
        b2 = b1;
        b1 = b0;
    }
    return (t * b1 - b2 + u_splat_cheb[0]) * vec4(lessThan(q, vec4(1.0)));
}

float w_splat(float r2) {
    return w_splat4(vec4(r2)).x;
}
#else
float w_splat(float r2) {
    return w_density(r2);
}
#endif

vec3 grad_density(vec3 r, float r2) {
#if defined(DENSITY_WENDLAND)
    return grad_wendland(r, sqrt(r2));
#else
    return grad_poly6(r, r2);
#endif
}

// grad W of the pressure force (Params.pressure_kernel)
vec3 grad_pressure(vec3 r, float len) {
#if defined(PRESSURE_WENDLAND)
    return grad_wendland(r, len);
#elif defined(PRESSURE_POLY6)
    return grad_poly6(r, len * len);
#else
    return grad_spiky(r, len);
#endif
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

// A pair's pressure at r^2: Müller's (p_a + p_b) / 2 plus the short-range part
// p_r (W_rho(r) / W_rho(s))^4, s the spacing, which keeps particles apart where
// the clamped pressure is 0 (Params.repulsion; glsph/model/kernels.py)
#if defined(HAS_REPULSION)
uniform float u_repulsion;          // p_r = repulsion k rho_0
uniform float u_inv_w_spacing;      // 1 / W_rho(s)
#endif
float pair_pressure(float p_a, float p_b, float r2) {
    float p = 0.5 * (p_a + p_b);
#if defined(HAS_REPULSION)
    float f = w_density(r2) * u_inv_w_spacing;
    f *= f;
    p += u_repulsion * f * f;
#endif
    return p;
}

// ---- atlas addressing: slice k is attachment k % 4, tile k / 4 ----

ivec2 tile_origin(int tile) {
    return ivec2(tile % u_tile_cols, tile / u_tile_cols) * u_grid.xy;
}

vec3 cell_center(ivec3 cell) {
    return (vec3(cell - u_margin) + 0.5) * u_dx;
}

// One of an atlas's four attachments by a runtime index: GLSL indexes sampler
// arrays by constant expressions only, so a branch picks it. `read` is texel_of
// (a texelFetch) or filtered_at (a textureLod at uv); every four-way choice of
// the shaders goes through this one macro.
#define FROM_ATTACHMENT(a, read, a0, a1, a2, a3, at) ((a) == 0 ? read(a0, at) : (a) == 1 ? read(a1, at) : (a) == 2 ? read(a2, at) : read(a3, at))
vec4 texel_of(sampler2D s, ivec2 texel) { return texelFetch(s, texel, 0); }
vec4 filtered_at(sampler2D s, vec2 uv) { return textureLod(s, uv, 0.0); }

vec4 atlas_fetch(sampler2D a0, sampler2D a1, sampler2D a2, sampler2D a3, ivec3 cell) {
    return FROM_ATTACHMENT(cell.z & 3, texel_of, a0, a1, a2, a3, tile_origin(cell.z >> 2) + cell.xy);
}

// ---- sampling on cell centres: a stencil of STENCIL^3 cells ----
// Trilinear (2 per axis), Catmull-Rom (4 per axis: it reproduces quadratics,
// so its error falls as dx^3 where trilinear's falls as dx^2) or Keys' six-point
// cubic convolution (6 per axis: it reproduces cubics, error as dx^4; at 2.4
// spacings per h Wendland's gradient peaks within 1.6 cells of a particle, finer
// than Catmull-Rom follows on 6.4 cells per h).
// The field's margin holds the whole stencil of any particle in the domain;
// the clamps only guard a position outside it.

#if defined(SAMPLING_CUBIC6)
#define STENCIL 6
#elif defined(SAMPLING_CUBIC)
#define STENCIL 4
#else
#define STENCIL 2
#endif
#define STENCIL_CELLS (STENCIL * STENCIL * STENCIL)

struct Stencil {
    ivec3 base;                                  // lowest cell of the stencil
    float wx[STENCIL], wy[STENCIL], wz[STENCIL]; // weights per axis
};

#if STENCIL == 6
// Keys' kernel at |s| cells from a node, piece by piece: |s| < 1, < 2, < 3.
float keys_near(float s) { return ((4.0 / 3.0) * s - 7.0 / 3.0) * s * s + 1.0; }
float keys_mid(float s) { return ((-7.0 / 12.0 * s + 3.0) * s - 59.0 / 12.0) * s + 2.5; }
float keys_far(float s) { return ((1.0 / 12.0 * s - 2.0 / 3.0) * s + 1.75) * s - 1.5; }
#endif

void axis_weights(float f, out float w[STENCIL]) {
#if STENCIL == 6
    w[0] = keys_far(2.0 + f);  w[1] = keys_mid(1.0 + f);  w[2] = keys_near(f);
    w[3] = keys_near(1.0 - f); w[4] = keys_mid(2.0 - f);  w[5] = keys_far(3.0 - f);
#elif STENCIL == 4
    float f2 = f * f, f3 = f2 * f;
    w[0] = 0.5 * (2.0 * f2 - f - f3);
    w[1] = 0.5 * (2.0 - 5.0 * f2 + 3.0 * f3);
    w[2] = 0.5 * (f + 4.0 * f2 - 3.0 * f3);
    w[3] = 0.5 * (f3 - f2);
#else
    w[0] = 1.0 - f;
    w[1] = f;
#endif
}

Stencil stencil_at(vec3 p) {
    vec3 u = p / u_dx - 0.5 + float(u_margin);
    vec3 fl = floor(u);
    vec3 f = u - fl;
    Stencil t;
    t.base = ivec3(fl) - (STENCIL / 2 - 1);
#if STENCIL > 2
    // the whole stencil kept on the field grid (only a point more than half a
    // cell outside the domain moves it), so no cell needs a clamp of its own
    t.base = clamp(t.base, ivec3(0), u_grid - STENCIL);
#endif
    axis_weights(f.x, t.wx);
    axis_weights(f.y, t.wy);
    axis_weights(f.z, t.wz);
    return t;
}

ivec3 stencil_cell_at(Stencil t, ivec3 o) {
    return clamp(t.base + o, ivec3(0), u_grid - 1);   // (a no-op for the cubic stencils)
}

ivec3 stencil_cell(Stencil t, int c) {
    return stencil_cell_at(t, ivec3(c % STENCIL, (c / STENCIL) % STENCIL, c / (STENCIL * STENCIL)));
}

float stencil_weight(Stencil t, int c) {
    return t.wx[c % STENCIL] * t.wy[(c / STENCIL) % STENCIL] * t.wz[c / (STENCIL * STENCIL)];
}

#if STENCIL > 2
// The stencil's STENCIL^2 cells of one slice, from one attachment: (x, y) weights.
vec4 slice_sum(sampler2D a, ivec2 texel0, Stencil t) {
    vec4 s = vec4(0.0);
    for (int j = 0; j < STENCIL; ++j) {
        vec4 row = vec4(0.0);
        for (int i = 0; i < STENCIL; ++i)
            row += t.wx[i] * texelFetch(a, texel0 + ivec2(i, j), 0);
        s += t.wy[j] * row;
    }
    return s;
}

// A cubic stencil's slices are consecutive k, and slice k lies in attachment
// k % 4: each attachment holds the stencil's slice z0 (and z0 + 4 for six
// slices), visited without a branch that would diverge between particles.
vec4 cubic_attachment(sampler2D a, int attachment, Stencil t) {
    int z = (attachment - t.base.z) & 3;
    int k = t.base.z + z;
    vec4 s = t.wz[z] * slice_sum(a, tile_origin(k >> 2) + t.base.xy, t);
#if STENCIL == 6
    if (z < 2)
        s += t.wz[z + 4] * slice_sum(a, tile_origin((k + 4) >> 2) + t.base.xy, t);
#endif
    return s;
}
#endif

vec4 sample_exact(sampler2D a0, sampler2D a1, sampler2D a2, sampler2D a3, vec3 p) {
    Stencil t = stencil_at(p);
#if STENCIL > 2
    return cubic_attachment(a0, 0, t) + cubic_attachment(a1, 1, t)
         + cubic_attachment(a2, 2, t) + cubic_attachment(a3, 3, t);
#else
    vec4 s = vec4(0.0);
    for (int c = 0; c < STENCIL_CELLS; ++c)
        s += stencil_weight(t, c) * atlas_fetch(a0, a1, a2, a3, stencil_cell(t, c));
    return s;
#endif
}

// Bilinear filtering by the texture unit inside one slice; clamped half a
// texel inside the tile so that neighbouring tiles never bleed in.
vec4 sample_slice_hw(sampler2D a0, sampler2D a1, sampler2D a2, sampler2D a3, int k, vec2 xy) {
    vec2 texel = vec2(tile_origin(k >> 2)) + clamp(xy / u_dx + float(u_margin), vec2(0.5), vec2(u_grid.xy) - 0.5);
    return FROM_ATTACHMENT(k & 3, filtered_at, a0, a1, a2, a3, texel / u_atlas_size);
}

vec4 sample_hardware(sampler2D a0, sampler2D a1, sampler2D a2, sampler2D a3, vec3 p) {
    Stencil t = stencil_at(p);
    vec4 s0 = sample_slice_hw(a0, a1, a2, a3, stencil_cell(t, 0).z, p.xy);
    vec4 s1 = sample_slice_hw(a0, a1, a2, a3, stencil_cell(t, 4).z, p.xy);
    return mix(s0, s1, t.wz[1]);
}

vec4 sample_field(sampler2D a0, sampler2D a1, sampler2D a2, sampler2D a3, vec3 p) {
#if defined(SAMPLING_HARDWARE)
    return sample_hardware(a0, a1, a2, a3, p);
#else
    return sample_exact(a0, a1, a2, a3, p);
#endif
}
