#version 330 core
// Terrain mode, drawn directly (offscreen pictures, and the window while the camera moves):
// pass 0 the terrain, shaded as terrain_shade.glsl says; pass 1 the shadow surface: only over
// hidden cells, translucent, up to a depth above ground.
in vec3 vWorld;
in vec3 vNormal;
in vec3 vGeomNormal;
in float vHeight;
in float vShadowDepth;

uniform int uPass;
uniform vec3 uEye;
uniform vec3 uShadowColor;
uniform float uAlpha;
uniform float uShadowMaxDepth;  // metres above the ground: the shadow surface fades out up to it

out vec4 fragColor;

#include "terrain_shade.glsl"

void main() {
    vec3 n = normalize(vNormal);
    bool wall = abs(vGeomNormal.z) < 1e-4;
    if (uPass == 1) {
        uint state = uHaveFrame ? texelFetch(uState, stateCell(shadeCell(vWorld.xy, wall, vGeomNormal.xy)), 0).r : 2u;
        if (state != 0u || wall) discard;
        float d = abs(dot(n, normalize(kSun)));
        // Far from the observer the shadow surface climbs far above the ground and would veil
        // the view: it fades out between 60 % and 100 % of the chosen depth.
        if (vShadowDepth > uShadowMaxDepth) discard;
        float fade = 1.0 - smoothstep(0.6 * uShadowMaxDepth, uShadowMaxDepth, vShadowDepth);
        fragColor = vec4(uShadowColor * (0.6 + 0.45 * d), uAlpha * fade);
        return;
    }
    if (dot(n, uEye - vWorld) < 0.0) n = -n;
    fragColor = vec4(terrainColor(vWorld.xy, vHeight, terrainLight(n), wall, vGeomNormal.xy), 1.0);
}
