#version 430 core
// Surface style, pass 3 (run along x, then y, a few times): a bilateral Gaussian on the
// eye distance. The spatial width follows a world-space radius, so near and far liquid
// are smoothed alike; the range term keeps separate layers (a splash in front of the
// pool) from blurring into each other.
#include "render_common.glsl"

uniform sampler2D distances;    // eye distance, 0 = no liquid
uniform ivec2 direction;        // (1, 0) or (0, 1)
uniform float filter_radius;    // world units
uniform float depth_falloff;    // world units: the range term's standard deviation
uniform int max_radius_px;      // caps the cost for liquid close to the camera

out float smoothed;

void main() {
    ivec2 size = textureSize(distances, 0);
    ivec2 px = ivec2(gl_FragCoord.xy);
    float z = texelFetch(distances, px, 0).r;
    if (z <= 0.0) {
        smoothed = 0.0;
        return;
    }
    float radius_px = min(filter_radius * pixels_per_unit(z), float(max_radius_px));
    int taps = int(ceil(radius_px));
    float spatial = 0.5 / max(0.25 * radius_px * radius_px, 0.25);  // sigma = radius / 2
    float range = 0.5 / (depth_falloff * depth_falloff);
    float sum = 0.0, weights = 0.0;
    for (int i = -taps; i <= taps; ++i) {
        ivec2 q = clamp(px + i * direction, ivec2(0), size - 1);
        float zq = texelFetch(distances, q, 0).r;
        if (zq <= 0.0) continue;
        float dz = zq - z;
        float w = exp(-float(i * i) * spatial - dz * dz * range);
        sum += w * zq;
        weights += w;
    }
    smoothed = sum / weights;   // the centre tap always counts, so weights > 0
}
