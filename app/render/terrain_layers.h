// The layers of the terrain mode, ViewLayers over one TerrainLayer primitive (terrain_layer.h:
// the heightfield mesh and the viewshed textures) and one TerrainStyle, which the mode owns:
//
//   TerrainSurfaceLayer   the lit heightfield, each cell tinted visible / hidden (opaque)
//   LowestVisibleLayer    the lowest visible altitude over each hidden cell (gdal_viewshed's DEM
//                         mode), translucent, up to a depth above the ground, fading out
#pragma once

#include "app/render/render_settings.h"
#include "app/render/terrain_layer.h"
#include "app/render/view_layer.h"

namespace vantage::render {

class TerrainSurfaceLayer : public ViewLayer {
public:
    TerrainSurfaceLayer(TerrainLayer& gpu, TerrainStyle& style) : gpu_(gpu), style_(style) {}
    std::string_view name() const override { return "terrain"; }
    std::string_view description() const override { return "The elevation raster, lit, tinted by the viewshed"; }
    LayerPass pass() const override { return LayerPass::Opaque; }
    bool hasData() const override { return gpu_.triangleCount() > 0; }
    void draw(const ViewContext& ctx) override;
    void drawOptions() override;

private:
    TerrainLayer& gpu_;
    TerrainStyle& style_;
};

class LowestVisibleLayer : public ViewLayer {
public:
    LowestVisibleLayer(TerrainLayer& gpu, TerrainStyle& style) : gpu_(gpu), style_(style) {}
    std::string_view name() const override { return "lowest visible altitude"; }
    std::string_view description() const override {
        return "Over each hidden cell, the lowest altitude the observer sees there (gdal_viewshed's DEM mode): "
               "the terrain's shadow surface, translucent";
    }
    LayerPass pass() const override { return LayerPass::Translucent; }
    bool hasData() const override { return gpu_.hasFrame(); }
    void draw(const ViewContext& ctx) override;
    void drawOptions() override;

private:
    TerrainLayer& gpu_;
    TerrainStyle& style_;
};

}  // namespace vantage::render
