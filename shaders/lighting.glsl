// Shared by surface.frag, gbuffer.frag and composite.frag (inserted where they say
// #include "lighting.glsl"; app/render/gl_resources.cpp resolves it from the embedded shaders).
//
// Two-sided Blinn-Phong with a hemisphere ambient term and a fill light; a grey-to-colour ramp
// with height (ground context); and the "seen" tint: psi (a 3D texture) is probed a small
// distance off the surface along the normal, psi > 0 there means the observer sees the point
// (eq. 2.2). Lighting is linear in the base colour, so mixing lit colours equals lighting the
// mixed colour (the G-buffer path relies on this).
uniform vec3 uColor;        // base colour (sRGB)
uniform vec3 uColorLow;     // colour at the bottom of the height range (uHeightRange)
uniform vec2 uHeightRange;  // z range for the low -> base colour ramp (x >= y disables it)
uniform vec3 uEye;
uniform vec3 uLightDir;     // unit, toward the key light
uniform float uSpecular;

uniform bool uVisibilityTint;
uniform sampler3D uPsi;
uniform vec3 uPsiScale;     // world -> texture coordinates: tc = p * scale + offset
uniform vec3 uPsiOffset;
uniform float uProbe;       // probe distance off the surface (world units)
uniform vec3 uSeenColor;

const float kSeenMix = 0.65;

// The normal facing the eye.
vec3 facingNormal(vec3 world, vec3 n) {
    return dot(n, uEye - world) < 0.0 ? -n : n;
}

vec3 baseColor(vec3 world) {
    if (uHeightRange.x < uHeightRange.y) return mix(uColorLow, uColor, smoothstep(uHeightRange.x, uHeightRange.y, world.z));
    return uColor;
}

vec3 lit(vec3 base, vec3 world, vec3 n) {
    vec3 v = normalize(uEye - world);
    vec3 l = normalize(uLightDir);
    vec3 fillDir = normalize(vec3(-l.x, -l.y, 0.35));
    float diffuse = max(dot(n, l), 0.0);
    float fill = max(dot(n, fillDir), 0.0);
    float hemi = 0.5 + 0.5 * n.z;
    vec3 h = normalize(l + v);
    // pow(s, 48) as s^32 * s^16 (six products: a software rasteriser's pow is exp2(48 log2 s)).
    float s = max(dot(n, h), 0.0);
    float s2 = s * s, s4 = s2 * s2, s8 = s4 * s4, s16 = s8 * s8;
    float spec = s16 * s16 * s16 * uSpecular;
    return base * (0.30 + 0.22 * hemi + 0.55 * diffuse + 0.15 * fill) + vec3(spec);
}

// Where psi is probed for a surface point.
vec3 probePoint(vec3 world, vec3 n) { return world + n * uProbe; }

// 0 (hidden) .. 1 (seen), from psi at the probe point.
float seenAmount(vec3 probe) {
    float psi = texture(uPsi, probe * uPsiScale + uPsiOffset).r;
    return smoothstep(0.15 * uProbe, 0.6 * uProbe, psi);
}

vec3 shadeSurface(vec3 world, vec3 n) {
    n = facingNormal(world, n);
    vec3 base = baseColor(world);
    if (uVisibilityTint) base = mix(base, uSeenColor, kSeenMix * seenAmount(probePoint(world, n)));
    return min(lit(base, world, n), vec3(1.0));
}
