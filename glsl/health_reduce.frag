#version 430 core
// Health check, further reduction levels: 2 x 2 blocks of the level below,
// combined as max, max, max, min and sum, sum, min, sum (see health_first.frag).

uniform sampler2D u_extremes;
uniform sampler2D u_counts;
uniform ivec2 u_source_size;

layout(location = 0) out vec4 out_extremes;
layout(location = 1) out vec4 out_counts;

void main() {
    vec4 extremes = vec4(0.0, 0.0, 0.0, 1.0e30);
    vec4 counts = vec4(0.0, 0.0, 1.0e30, 0.0);
    ivec2 base = 2 * ivec2(gl_FragCoord.xy);
    for (int k = 0; k < 4; ++k) {
        ivec2 texel = base + ivec2(k & 1, k >> 1);
        if (texel.x >= u_source_size.x || texel.y >= u_source_size.y)
            continue;
        vec4 e = texelFetch(u_extremes, texel, 0);
        vec4 c = texelFetch(u_counts, texel, 0);
        extremes = vec4(max(extremes.xyz, e.xyz), min(extremes.w, e.w));
        counts = vec4(counts.xy + c.xy, min(counts.z, c.z), counts.w + c.w);
    }
    out_extremes = extremes;
    out_counts = counts;
}
