// Shared by terrain_composite.frag and terrain_composite_depth.frag (the cached terrain
// re-shaded with this frame's viewshed, app/render/terrain_gbuffer.h): a terrain pixel takes the
// colour its cell's state selects among the three terrain_gbuffer.frag stored.
uniform usampler2D uG;
uniform usampler2D uState;   // R8UI: 0 hidden, 1 visible, 2 out of range, 3 nodata
uniform int uLevel;          // the viewshed's level (terrain_shade.glsl's stateCell)
uniform bool uTint;
uniform bool uHaveFrame;
uniform vec2 uOrigin;        // lower-left corner of the viewport in the framebuffer

ivec2 localPixel() { return ivec2(gl_FragCoord.xy - uOrigin); }

vec4 cachedTerrainColor(ivec2 px) {
    uvec4 g = texelFetch(uG, px, 0);
    uint state = texelFetch(uState, ivec2(g.w & 0xffffu, g.w >> 16) / max(uLevel, 1), 0).r;
    uint c = (uTint && uHaveFrame) ? (state == 1u ? g.y : (state == 0u ? g.z : g.x)) : g.x;
    return vec4(float(c & 255u), float((c >> 8) & 255u), float(c >> 16), 255.0) / 255.0;
}
