#version 330 core
// The cached terrain's colours (terrain_composite.glsl), drawn with composite.vert at depth 1 and
// GL_GREATER after the G-buffer's depth was blitted into the target: only terrain pixels are
// shaded (early depth test); the others keep the background.
out vec4 fragColor;

#include "terrain_composite.glsl"

void main() {
    fragColor = cachedTerrainColor(localPixel());
}
