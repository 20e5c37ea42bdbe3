#version 430 core
// Starts an atlas from a static one instead of from zero: the density pass
// adds its splats onto the walls' density (glsph/model/walls.py). Texel to texel.
uniform sampler2D u_base0;
uniform sampler2D u_base1;
uniform sampler2D u_base2;
uniform sampler2D u_base3;

layout(location = 0) out vec4 out0;
layout(location = 1) out vec4 out1;
layout(location = 2) out vec4 out2;
layout(location = 3) out vec4 out3;

void main() {
    ivec2 texel = ivec2(gl_FragCoord.xy);
    out0 = texelFetch(u_base0, texel, 0);
    out1 = texelFetch(u_base1, texel, 0);
    out2 = texelFetch(u_base2, texel, 0);
    out3 = texelFetch(u_base3, texel, 0);
}
