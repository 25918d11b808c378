#version 330 core
// Terrain mode: hillshade-like lighting (sun from the north-west, 45 degrees up, as gdaldem),
// a muted hypsometric colour ramp, and the viewshed per full-resolution cell (texelFetch, so a
// decimated mesh still shows every cell): visible green, hidden darkened, out of range untinted.
// Walls (city models: normal z = 0) take the cell in front of them (the lower side): a wall point
// is seen when it faces the observer and lies above that cell's lowest visible altitude.
// Pass 1, the shadow surface: only over hidden cells, translucent, up to a depth above ground.
in vec3 vWorld;
in vec3 vNormal;
in vec3 vGeomNormal;
in float vHeight;
in float vShadowDepth;

uniform int uPass;
uniform usampler2D uState;   // R8UI: 0 hidden, 1 visible, 2 out of range, 3 nodata
uniform sampler2D uLowest;
uniform ivec2 uCells;
uniform vec2 uCellSize;
uniform bool uTint;
uniform bool uHaveFrame;
uniform vec2 uHeightRange;   // metres
uniform vec3 uEye;
uniform vec2 uObserverXY;    // world
uniform vec3 uShadowColor;
uniform float uAlpha;
uniform float uShadowMaxDepth;  // metres above the ground: the shadow surface fades out up to it

out vec4 fragColor;

ivec2 cellAt(vec2 xy) {
    int c = int(floor(xy.x / uCellSize.x));
    int r = uCells.y - 1 - int(floor(xy.y / uCellSize.y));
    return clamp(ivec2(c, r), ivec2(0), uCells - 1);
}

vec3 ramp(float t) {
    vec3 c0 = vec3(0.56, 0.62, 0.50);  // low: grey-green
    vec3 c1 = vec3(0.80, 0.76, 0.60);  // sand
    vec3 c2 = vec3(0.66, 0.55, 0.44);  // brown
    vec3 c3 = vec3(0.93, 0.92, 0.90);  // high: light grey
    t = clamp(t, 0.0, 1.0);
    if (t < 0.35) return mix(c0, c1, t / 0.35);
    if (t < 0.75) return mix(c1, c2, (t - 0.35) / 0.4);
    return mix(c2, c3, (t - 0.75) / 0.25);
}

void main() {
    vec3 n = normalize(vNormal);
    bool wall = abs(vGeomNormal.z) < 1e-4;
    vec2 probe = vWorld.xy + (wall ? vGeomNormal.xy * 0.5 * uCellSize : vec2(0.0));
    ivec2 cell = cellAt(probe);
    uint state = uHaveFrame ? texelFetch(uState, cell, 0).r : 2u;
    if (uPass == 1) {
        if (state != 0u || wall) discard;
        float d = abs(dot(n, normalize(vec3(-0.5, 0.5, 0.707))));
        // Far from the observer the shadow surface climbs far above the ground and would veil
        // the view: it fades out between 60 % and 100 % of the chosen depth.
        if (vShadowDepth > uShadowMaxDepth) discard;
        float fade = 1.0 - smoothstep(0.6 * uShadowMaxDepth, uShadowMaxDepth, vShadowDepth);
        fragColor = vec4(uShadowColor * (0.6 + 0.45 * d), uAlpha * fade);
        return;
    }
    if (dot(n, uEye - vWorld) < 0.0) n = -n;
    float span = max(uHeightRange.y - uHeightRange.x, 1e-6);
    vec3 base = ramp((vHeight - uHeightRange.x) / span);
    if (uTint && uHaveFrame) {
        bool seen;
        bool known = state < 2u;
        if (wall) {
            float lowest = texelFetch(uLowest, cell, 0).r;
            seen = known && vHeight >= lowest - 0.05 && dot(vGeomNormal.xy, uObserverXY - vWorld.xy) > 0.0;
        } else {
            seen = state == 1u;
        }
        if (known) base = seen ? mix(base, vec3(0.16, 0.82, 0.20), 0.65) : mix(base * 0.78, vec3(0.36, 0.34, 0.42), 0.22);
    }
    vec3 l = normalize(vec3(-0.5, 0.5, 0.707));  // sun: azimuth 315, altitude 45
    float diffuse = max(dot(n, l), 0.0);
    float hemi = 0.5 + 0.5 * n.z;
    vec3 c = base * (0.22 + 0.18 * hemi + 0.78 * diffuse);
    fragColor = vec4(min(c, vec3(1.0)), 1.0);
}
