#version 330 core
// Scene mode's cumulative visibility: the class of the grid node nearest to each point of the
// quad (a node-centred R8UI texture of the plane's nodes: 0 hidden for all time, 1 visible at
// some time, 2 visible for all time, 3 none - inside an occluder), translucent.
in vec3 vWorld;

uniform usampler2D uClasses;
uniform vec3 uOrigin;    // world position of node (0, 0[, 0])
uniform vec3 uSpacing;   // node spacing per world axis
uniform ivec2 uAxes;     // the world axes along the texture's s and t
uniform ivec2 uSize;     // nodes along s and t
uniform float uAlpha;
uniform vec3 uClassColor[3];

out vec4 fragColor;

void main() {
    vec2 q = vec2((vWorld[uAxes.x] - uOrigin[uAxes.x]) / uSpacing[uAxes.x],
                  (vWorld[uAxes.y] - uOrigin[uAxes.y]) / uSpacing[uAxes.y]);
    ivec2 node = clamp(ivec2(floor(q + 0.5)), ivec2(0), uSize - 1);
    uint c = texelFetch(uClasses, node, 0).r;
    if (c > 2u) discard;
    fragColor = vec4(uClassColor[c], uAlpha);
}
