// A colour map (engine/colormap.h) as a 256-texel 1D RGBA8 texture.
#pragma once

#include "app/render/gl_resources.h"
#include "app/render/colormap.h"

namespace vantage::render {

class ColormapTexture {
public:
    void set(Colormap map);  // uploads when the map changes
    void bind(int unit) const;
    Colormap map() const { return map_; }

private:
    TextureName texture_;
    Colormap map_ = Colormap::Viridis;
};

}  // namespace vantage::render
