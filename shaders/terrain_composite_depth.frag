#version 330 core
// The cached terrain's colours (terrain_composite.glsl) and depth, for targets whose depth format
// differs from the G-buffer's (no blit): pixels without terrain are discarded (they keep the
// background), the others write their cached depth.
uniform sampler2D uGDepth;

out vec4 fragColor;

#include "terrain_composite.glsl"

void main() {
    ivec2 px = localPixel();
    float depth = texelFetch(uGDepth, px, 0).r;
    if (depth >= 1.0) discard;
    fragColor = cachedTerrainColor(px);
    gl_FragDepth = depth;
}
