// Shared by terrain.frag (the terrain drawn directly), terrain_gbuffer.frag and
// terrain_composite.frag (the cached G-buffer, app/render/terrain_gbuffer.h); inserted where they say
// #include "terrain_shade.glsl". The colour of a terrain point is a hillshade-like light factor
// (sun from the north-west, 45 degrees up, as gdaldem) times a muted hypsometric colour ramp,
// tinted by the viewshed of its full-resolution cell (texelFetch, so a decimated mesh still
// shows every cell): visible green, hidden darkened, out of range untinted. Walls (city models:
// normal z = 0) take the cell in front of them (the lower side): a wall point is seen when it
// faces the observer and lies above that cell's lowest visible altitude. Both paths call the
// same functions with the same inputs, so they give the same colours.
uniform usampler2D uState;   // R8UI: 0 hidden, 1 visible, 2 out of range, 3 nodata
uniform sampler2D uLowest;   // R32F: lowest visible altitude, metres
uniform ivec2 uCells;
uniform int uLevel;          // the viewshed's level: full-resolution cell (c, r) is its texel (c, r) / uLevel
uniform vec2 uCellSize;
uniform bool uTint;
uniform bool uHaveFrame;
uniform vec2 uHeightRange;   // metres
uniform vec2 uObserverXY;    // world

const vec3 kSun = vec3(-0.5, 0.5, 0.707);  // azimuth 315, altitude 45 (normalised where used)

ivec2 cellAt(vec2 xy) {
    int c = int(floor(xy.x / uCellSize.x));
    int r = uCells.y - 1 - int(floor(xy.y / uCellSize.y));
    return clamp(ivec2(c, r), ivec2(0), uCells - 1);
}

// The viewshed texel of a full-resolution cell (a drag's viewshed may be of the raster's level-k
// copy; unset, uLevel is 0: full resolution).
ivec2 stateCell(ivec2 cell) { return cell / max(uLevel, 1); }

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

// The light factor of a unit normal facing the eye (multiplies the base colour).
float terrainLight(vec3 n) {
    vec3 l = normalize(kSun);
    float diffuse = max(dot(n, l), 0.0);
    float hemi = 0.5 + 0.5 * n.z;
    return 0.22 + 0.18 * hemi + 0.78 * diffuse;
}

// The full-resolution cell whose viewshed colours a surface point (walls: the cell in front).
ivec2 shadeCell(vec2 xy, bool wall, vec2 wallNormal) {
    return cellAt(xy + (wall ? wallNormal * 0.5 * uCellSize : vec2(0.0)));
}

vec3 baseColor(float height) {
    float span = max(uHeightRange.y - uHeightRange.x, 1e-6);
    return ramp((height - uHeightRange.x) / span);
}

vec3 seenTint(vec3 base) { return mix(base, vec3(0.16, 0.82, 0.20), 0.65); }
vec3 hiddenTint(vec3 base) { return mix(base * 0.78, vec3(0.36, 0.34, 0.42), 0.22); }

// The final colour of a terrain point: world xy, height (metres), light factor, and for walls
// the mesh normal's horizontal part.
vec3 terrainColor(vec2 xy, float height, float light, bool wall, vec2 wallNormal) {
    ivec2 cell = shadeCell(xy, wall, wallNormal);
    uint state = uHaveFrame ? texelFetch(uState, stateCell(cell), 0).r : 2u;
    vec3 base = baseColor(height);
    if (uTint && uHaveFrame) {
        bool seen;
        bool known = state < 2u;
        if (wall) {
            float lowest = texelFetch(uLowest, stateCell(cell), 0).r;
            seen = known && height >= lowest - 0.05 && dot(wallNormal, uObserverXY - xy) > 0.0;
        } else {
            seen = state == 1u;
        }
        if (known) base = seen ? seenTint(base) : hiddenTint(base);
    }
    return min(base * light, vec3(1.0));
}
