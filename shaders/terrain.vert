#version 330 core
// Terrain mode (app/render/terrain_layer.h): the heightfield mesh, in metres, scaled vertically by
// uExaggeration here (so changing the exaggeration costs no re-upload). Pass 1 draws the same mesh
// as the shadow surface: each corner lifted to the mean of the lowest visible altitudes of the
// four full-resolution cells around it (a NaN cell - out of range - leaves a hole), which
// TerrainLayer computes per viewshed on the CPU (it needs it for culling too) and streams as
// attribute 2.
layout(location = 0) in vec3 aPosition;
layout(location = 1) in vec3 aNormal;
layout(location = 2) in float aLowest;  // pass 1: the mean lowest visible altitude at this corner

uniform mat4 uViewProj;
uniform float uExaggeration;
uniform int uPass;              // 0 terrain, 1 shadow surface
uniform float uLift;            // metres above the shadow altitude (keeps it off the ground)

out vec3 vWorld;    // exaggerated world position
out vec3 vNormal;   // exaggerated-geometry normal
out vec3 vGeomNormal;  // the mesh's normal (metres): walls have z = 0
out float vHeight;  // metres
out float vShadowDepth;  // pass 1: shadow altitude - ground, metres

void main() {
    float z = aPosition.z;
    vShadowDepth = 0.0;
    if (uPass == 1) {
        z = aLowest + uLift;
        vShadowDepth = z - aPosition.z;
    }
    vHeight = z;
    vWorld = vec3(aPosition.xy, z * uExaggeration);
    vGeomNormal = aNormal;
    vNormal = normalize(vec3(aNormal.xy * uExaggeration, aNormal.z));  // inverse transpose of diag(1, 1, E), scaled
    gl_Position = uViewProj * vec4(vWorld, 1.0);
}
