#version 330 core
// The cumulative visibility of a trajectory draped on the terrain (app/render/cumulative_layers.h),
// drawn with terrain.vert (pass 0) over the terrain: each full-resolution cell coloured by its
// class (hidden for all time / visible at some time / visible for all time, paper Fig. 13),
// mixed with the terrain's height colour and lit like it (terrain_shade.glsl), so the relief
// stays readable. Nodata cells (class 3) are left to the terrain below.
in vec3 vWorld;
in vec3 vNormal;
in vec3 vGeomNormal;
in float vHeight;
in float vShadowDepth;

uniform usampler2D uClasses;  // R8UI per cell: 0 hidden always, 1 visible sometimes, 2 visible always, 3 none
uniform vec3 uEye;
uniform float uAlpha;
uniform float uMix;           // how much of the class colour (the rest: the height colour)
uniform vec3 uClassColor[3];

out vec4 fragColor;

#include "terrain_shade.glsl"

void main() {
    vec3 n = normalize(vNormal);
    bool wall = abs(vGeomNormal.z) < 1e-4;
    uint c = texelFetch(uClasses, shadeCell(vWorld.xy, wall, vGeomNormal.xy), 0).r;
    if (c > 2u) discard;
    if (dot(n, uEye - vWorld) < 0.0) n = -n;
    vec3 col = mix(baseColor(vHeight), uClassColor[c], uMix) * terrainLight(n);
    fragColor = vec4(min(col, vec3(1.0)), uAlpha);
}
