#version 330 core
// Geometry pass of the cached terrain (app/render/terrain_gbuffer.h), with terrain.vert (pass 0),
// for the triangles that are not walls: per pixel the three colours it can take - untinted, seen,
// hidden (terrain_shade.glsl), as RGBA8 packed in a uint each - and the cell whose viewshed state
// picks one, so that a frame whose camera did not move only looks the state up
// (terrain_composite.frag).
in vec3 vWorld;
in vec3 vNormal;
in vec3 vGeomNormal;
in float vHeight;
in float vShadowDepth;

uniform vec3 uEye;

layout(location = 0) out uvec4 outG;  // packed colours: untinted, seen, hidden; cell col | row << 16

#include "terrain_shade.glsl"

// As the framebuffer would store the colour (unsigned normalised, rounded to nearest).
uint packColor(vec3 c) {
    uvec3 u = uvec3(clamp(c, 0.0, 1.0) * 255.0 + 0.5);
    return u.r | (u.g << 8) | (u.b << 16);
}

void main() {
    vec3 n = normalize(vNormal);
    if (dot(n, uEye - vWorld) < 0.0) n = -n;
    float light = terrainLight(n);
    vec3 base = baseColor(vHeight);
    ivec2 cell = cellAt(vWorld.xy);
    outG = uvec4(packColor(min(base * light, vec3(1.0))), packColor(min(seenTint(base) * light, vec3(1.0))),
                 packColor(min(hiddenTint(base) * light, vec3(1.0))), uint(cell.x) | (uint(cell.y) << 16));
}
