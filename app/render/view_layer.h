// The drawables a view mode registers, as the panel and the renderer see them.
//
// A ViewLayer is one thing on the screen (the occluders, the shadow boundary, the slice, the
// terrain, the observer's marker, ... and next the contour layers): it owns its GPU data (the
// primitives of mesh_layer.h, lines_layer.h, ...), its options (a plain struct it exposes, which
// the command line may set too), the panel widgets for them, and its draw. A mode registers its
// layers in a LayerStack in drawing order; the Renderer (renderer.h) draws the visible ones pass by
// pass (opaque, then translucent with depth writes off, then screen-space overlays), and the
// panel lists every registered layer with a visibility checkbox and its options. Nothing outside
// a layer knows what it draws.
#pragma once

#include "app/render/layer.h"

#include <cctype>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

namespace vantage::render {

enum class LayerPass {
    Opaque,       // depth test and writes on, no blending
    Translucent,  // depth test on, writes off, alpha blending (after every opaque layer)
    Overlay,      // screen space, no depth (last)
};

class ViewLayer {
public:
    virtual ~ViewLayer() = default;
    // Label in the panel's layer list (unique within a stack).
    virtual std::string_view name() const = 0;
    virtual LayerPass pass() const = 0;
    // False while there is nothing to draw (no frame yet): the renderer skips it.
    virtual bool hasData() const { return true; }
    virtual void draw(const ViewContext& ctx) = 0;
    // ImGui widgets of the layer's options, shown under its checkbox (none by default).
    virtual void drawOptions() {}
    // Tooltip of its checkbox (may be empty).
    virtual std::string_view description() const { return {}; }
    // True if, drawn in this context, the layer paints the background itself (the occluder
    // G-buffer composite): the renderer then skips its own.
    virtual bool drawsBackground(const ViewContext&) const { return false; }

    bool visible = true;
};

// The short name of a layer on the command line (render/gui --show/--hide): its name before any
// "{...}", lower case, words joined by '-' ("shadow surface {psi~ = 0}" -> "shadow-surface").
inline std::string layerKey(std::string_view name) {
    std::string key;
    for (char c : name.substr(0, name.find('{'))) {
        if (c == ' ') {
            if (!key.empty() && key.back() != '-') key += '-';
        } else {
            key += char(std::tolower(static_cast<unsigned char>(c)));
        }
    }
    while (!key.empty() && key.back() == '-') key.pop_back();
    return key;
}

class LayerStack {
public:
    template <class L, class... Args>
    L& add(Args&&... args) {
        auto layer = std::make_unique<L>(std::forward<Args>(args)...);
        L& ref = *layer;
        layers_.push_back(std::move(layer));
        return ref;
    }
    // Like add(), but drawn and listed just before `before` (at the end when it is not in the
    // stack): a layer added later that must come before one already there.
    template <class L, class... Args>
    L& insertBefore(const ViewLayer* before, Args&&... args) {
        auto layer = std::make_unique<L>(std::forward<Args>(args)...);
        L& ref = *layer;
        auto it = layers_.begin();
        while (it != layers_.end() && it->get() != before) ++it;
        layers_.insert(it, std::move(layer));
        return ref;
    }
    const std::vector<std::unique_ptr<ViewLayer>>& all() const { return layers_; }
    ViewLayer* find(std::string_view name) const {
        for (const auto& l : layers_)
            if (l->name() == name) return l.get();
        return nullptr;
    }
    // By layerKey() (or the full name).
    ViewLayer* findKey(std::string_view key) const {
        for (const auto& l : layers_)
            if (layerKey(l->name()) == key || l->name() == key) return l.get();
        return nullptr;
    }

private:
    std::vector<std::unique_ptr<ViewLayer>> layers_;
};

}  // namespace vantage::render
