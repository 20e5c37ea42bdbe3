// Reading the density field: at a particle (rho_j, optionally with its own
// splat's interpolation error removed) and at a cell (for p(P)). With
// HAS_WALLS the field starts from the static wall density (glsph/model/walls.py).
//
// Macros: PACKED_DENSITY, SAMPLING_HARDWARE, SELF_CORRECTION, HAS_WALLS, DENSITY_WENDLAND, SPLAT_FILTER

// rho_j of every particle, from the particle density pass (state texture layout)
uniform sampler2D u_particle_density;

float particle_density_of(ivec2 state_texel) {
    return texelFetch(u_particle_density, state_texel, 0).r;
}

uniform sampler2D u_density0;
uniform sampler2D u_density1;
uniform sampler2D u_density2;
uniform sampler2D u_density3;

#if defined(PACKED_DENSITY)
// Packed layout: slice k is channel k % 4 of attachment (k / 4) % 4, tile k / 16.
uniform int u_density_tile_cols;
uniform vec2 u_density_atlas_size;

ivec2 density_tile_origin(int tile) {
    return ivec2(tile % u_density_tile_cols, tile / u_density_tile_cols) * u_grid.xy;
}

float density_at_cell(ivec3 cell) {
    ivec2 texel = density_tile_origin(cell.z >> 4) + cell.xy;
    return FROM_ATTACHMENT((cell.z >> 2) & 3, texel_of, u_density0, u_density1, u_density2, u_density3, texel)[cell.z & 3];
}

// The densities of slices 4g .. 4g+3 at one (x, y): one fetch when packed,
// since those four slices are the four channels of one texel.
vec4 density_group(ivec2 cell_xy, int group) {
    ivec2 texel = density_tile_origin(group >> 2) + cell_xy;
    return FROM_ATTACHMENT(group & 3, texel_of, u_density0, u_density1, u_density2, u_density3, texel);
}

float density_slice_hw(int k, vec2 xy) {
    vec2 texel = vec2(density_tile_origin(k >> 4)) + clamp(xy / u_dx + float(u_margin), vec2(0.5), vec2(u_grid.xy) - 0.5);
    vec4 four = FROM_ATTACHMENT((k >> 2) & 3, filtered_at, u_density0, u_density1, u_density2, u_density3,
                                texel / u_density_atlas_size);
    return four[k & 3];
}

#if STENCIL > 2
// A cubic stencil's slices k0 .. k0 + STENCIL - 1 are channels of the packed
// texels of groups g0 = k0 / 4, g0 + 1 (and g0 + 2 for six slices), which sit
// in different attachments. Each attachment is visited once with the channel
// weights of the group it holds (zero if none): no branch that diverges
// between particles.
float cubic_density_attachment(sampler2D a, int attachment, Stencil t) {
    int g0 = t.base.z >> 2;
    int g = g0 + ((attachment - g0) & 3);
    bool holds = 4 * g <= t.base.z + STENCIL - 1;
    vec4 w = vec4(0.0);
    for (int c = 0; c < 4; ++c) {
        int z = 4 * g + c - t.base.z;
        w[c] = (holds && z >= 0 && z < STENCIL) ? t.wz[clamp(z, 0, STENCIL - 1)] : 0.0;
    }
    // a group beyond the stencil may lie beyond the atlas: fetch g0's texels instead
    return dot(w, slice_sum(a, density_tile_origin((holds ? g : g0) >> 2) + t.base.xy, t));
}
#endif

float sample_density(vec3 p) {
    Stencil t = stencil_at(p);
#if STENCIL > 2
    return cubic_density_attachment(u_density0, 0, t) + cubic_density_attachment(u_density1, 1, t)
         + cubic_density_attachment(u_density2, 2, t) + cubic_density_attachment(u_density3, 3, t);
#elif defined(SAMPLING_HARDWARE)
    return mix(density_slice_hw(stencil_cell(t, 0).z, p.xy), density_slice_hw(stencil_cell(t, 4).z, p.xy), t.wz[1]);
#else
    float s = 0.0;
    for (int c = 0; c < STENCIL_CELLS; ++c)
        s += stencil_weight(t, c) * density_at_cell(stencil_cell(t, c));
    return s;
#endif
}
#else
float density_at_cell(ivec3 cell) {
    return atlas_fetch(u_density0, u_density1, u_density2, u_density3, cell).r;
}

vec4 density_group(ivec2 cell_xy, int group) {
    ivec2 texel = tile_origin(group) + cell_xy;
    return vec4(texelFetch(u_density0, texel, 0).r, texelFetch(u_density1, texel, 0).r,
                texelFetch(u_density2, texel, 0).r, texelFetch(u_density3, texel, 0).r);
}

float sample_density(vec3 p) {
    return sample_field(u_density0, u_density1, u_density2, u_density3, p).r;
}
#endif

#if defined(HAS_WALLS)
// The walls' G (xyz) and L_w (w) in the force field's layout (slice k in
// attachment k % 4, tile k / 4). Their density is already in the density
// field: the density pass starts from it instead of from zero.
uniform sampler2D u_wall0;
uniform sampler2D u_wall1;
uniform sampler2D u_wall2;
uniform sampler2D u_wall3;

vec4 sample_wall(vec3 p) {
    return sample_field(u_wall0, u_wall1, u_wall2, u_wall3, p);
}
#endif

// rho_i = S_D(P_i); with SELF_CORRECTION the interpolated own splat is
// replaced by its exact value m W(0): the own splat is the sharpest part of
// the field at P_i, the one the sampling would get most wrong.
float particle_density(vec3 p) {
    float rho = sample_density(p);
#if defined(SELF_CORRECTION)
    Stencil t = stencil_at(p);
    float own = 0.0;
    // nested loops with constant bounds, unrolled: the weights' indices are constants then
    for (int k = 0; k < STENCIL; ++k)
        for (int j = 0; j < STENCIL; ++j)
            for (int i = 0; i < STENCIL; ++i) {
                vec3 r = cell_center(stencil_cell_at(t, ivec3(i, j, k))) - p;
                own += t.wx[i] * t.wy[j] * t.wz[k] * w_splat(dot(r, r));
            }
    rho += u_mass * (w_density(0.0) - own);
#endif
    return rho;
}
