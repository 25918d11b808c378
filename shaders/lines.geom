#version 330 core
// Widens each segment into a quad uWidth pixels wide (with square caps, so consecutive segments
// of a polyline join without gaps). Core profile has no wide lines, hence this shader.
layout(lines) in;
layout(triangle_strip, max_vertices = 4) out;

uniform vec2 uViewport;  // pixels
uniform float uWidth;    // pixels
uniform float uDepthBias;  // NDC depth pulled toward the eye: lines drawn on a surface stay in front of it

void main() {
    vec4 p0 = gl_in[0].gl_Position;
    vec4 p1 = gl_in[1].gl_Position;
    if (p0.w <= 0.0 || p1.w <= 0.0) return;  // behind the eye: skip (no clipping of segments)
    vec2 s0 = p0.xy / p0.w * 0.5 * uViewport;
    vec2 s1 = p1.xy / p1.w * 0.5 * uViewport;
    vec2 d = s1 - s0;
    float len = length(d);
    d = len > 1e-6 ? d / len : vec2(1.0, 0.0);
    vec2 nrm = vec2(-d.y, d.x) * (0.5 * uWidth);
    vec2 cap = d * (0.5 * uWidth);
    vec2 toNdc = 2.0 / uViewport;
    p0.z -= uDepthBias * p0.w;
    p1.z -= uDepthBias * p1.w;

    gl_Position = vec4((s0 - cap + nrm) * toNdc * p0.w, p0.z, p0.w); EmitVertex();
    gl_Position = vec4((s0 - cap - nrm) * toNdc * p0.w, p0.z, p0.w); EmitVertex();
    gl_Position = vec4((s1 + cap + nrm) * toNdc * p1.w, p1.z, p1.w); EmitVertex();
    gl_Position = vec4((s1 + cap - nrm) * toNdc * p1.w, p1.z, p1.w); EmitVertex();
    EndPrimitive();
}
