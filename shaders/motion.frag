#version 330 core
// The coarse occluder mesh while the camera moves (motion.vert): lit per pixel as surface.frag,
// tinted by the per-vertex seen amount.
in vec3 vWorld;
in vec3 vNormal;
in float vSeen;

out vec4 fragColor;

#include "lighting.glsl"

void main() {
    vec3 n = facingNormal(vWorld, normalize(vNormal));
    vec3 base = mix(baseColor(vWorld), uSeenColor, kSeenMix * vSeen);
    fragColor = vec4(min(lit(base, vWorld, n), vec3(1.0)), 1.0);
}
