#version 330 core
// The coarse occluder mesh drawn directly while the camera moves (app/render/occluder_gbuffer.h):
// surface.vert, plus the "seen" amount looked up in psi once per vertex (lighting.glsl's probe)
// instead of once per pixel, and interpolated - the mesh is the coarse one anyway until the
// camera stops, when the full mesh is shaded per pixel again.
layout(location = 0) in vec3 aPosition;
layout(location = 1) in vec3 aNormal;

uniform mat4 uViewProj;
uniform mat4 uModel;

out vec3 vWorld;
out vec3 vNormal;
out float vSeen;

#include "lighting.glsl"

void main() {
    vec4 world = uModel * vec4(aPosition, 1.0);
    vWorld = world.xyz;
    vNormal = mat3(uModel) * aNormal;
    vSeen = uVisibilityTint ? seenAmount(probePoint(vWorld, facingNormal(vWorld, normalize(vNormal)))) : 0.0;
    gl_Position = uViewProj * world;
}
