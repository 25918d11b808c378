#version 330 core
// Scene mode's cumulative visibility (app/render/cumulative_layers.h): a quad in world space (2D:
// the domain at z = 0; 3D: the plane of the psi slice).
layout(location = 0) in vec3 aPosition;

uniform mat4 uViewProj;

out vec3 vWorld;

void main() {
    vWorld = aPosition;
    gl_Position = uViewProj * vec4(aPosition, 1.0);
}
