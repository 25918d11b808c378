#include "app/render/contour_layers.h"

#include "engine/heightfield.h"

#include <cmath>

namespace vantage::render {

namespace {

// Paper Figs. 9-12: visible horizons cyan, visible terminators yellow.
const glm::vec4 kCyan{0.0f, 0.86f, 1.0f, 1.0f}, kYellow{1.0f, 0.84f, 0.0f, 1.0f};
const glm::vec4 kDimCyan{0.0f, 0.55f, 0.65f, 0.55f}, kDimYellow{0.7f, 0.6f, 0.1f, 0.55f};
// NDC depth bias of curves on a surface: enough to win against the surface they were traced on
// (they lie on its triangles, within the marching cubes' interpolation of it), small enough that
// a body in front still hides them.
constexpr float kSurfaceDepthBias = 4e-4f;

void appendRing(std::vector<glm::vec3>& out, glm::dvec2 c, double r) {
    const auto ring = circleSegments(glm::vec3(float(c.x), float(c.y), 0.0f), float(r), 20);
    out.insert(out.end(), ring.begin(), ring.end());
}

void appendPolyline(std::vector<glm::vec3>& out, const std::vector<glm::dvec3>& line) {
    for (std::size_t i = 1; i < line.size(); ++i) {
        out.emplace_back(line[i - 1]);
        out.emplace_back(line[i]);
    }
}

}  // namespace

ContourLayers::ContourLayers(LayerStack& stack, bool planar, float width) {
    const LayerPass pass = LayerPass::Opaque;
    const float bias = planar ? 0.0f : kSurfaceDepthBias;
    visibleHorizons = &stack.add<SegmentsLayer>(
        "visible horizons", "{phi = 0} n {hbar = 0} n {psi >= 0} (paper §3.1.1): where the observer's rays graze the occluders",
        pass, SegmentsLayer::Options{kCyan, width, bias});
    visibleTerminators = &stack.add<SegmentsLayer>(
        "visible terminators",
        "{phi = 0} n {psi~ = 0} on the visible surface (§3.1.2): where the grazing rays land on an occluder again",
        pass, SegmentsLayer::Options{kYellow, width, bias});
    hiddenHorizons = &stack.add<SegmentsLayer>("hidden horizons", "Horizons the observer does not see (psi < 0 there)",
                                               pass, SegmentsLayer::Options{kDimCyan, 0.6f * width, bias});
    hiddenTerminators = &stack.add<SegmentsLayer>(
        "hidden terminators", "Terminators on the hidden part of the surface", pass,
        SegmentsLayer::Options{kDimYellow, 0.6f * width, bias});
    hiddenHorizons->visible = false;
    hiddenTerminators->visible = false;
}

bool ContourLayers::anyShown() const {
    return visibleHorizons->visible || visibleTerminators->visible || hiddenHorizons->visible ||
           hiddenTerminators->visible;
}

std::size_t ContourLayers::curveCount() const { return count_; }

void ContourLayers::upload(const Contours3& c) {
    std::vector<glm::vec3> vh, vt, hh, ht;
    for (const ContourCurve3& k : c.horizons) appendPolyline(k.visible ? vh : hh, k.points);
    for (const ContourCurve3& k : c.terminators) appendPolyline(k.visible ? vt : ht, k.points);
    set(vh, vt, hh, ht, c.horizons.size() + c.terminators.size());
}

void ContourLayers::upload(const Contours2& c, double radius) {
    std::vector<glm::vec3> vh, vt, hh, ht;
    for (const ContourPoint2& p : c.horizons) appendRing(p.visible ? vh : hh, p.point, radius);
    for (const ContourPoint2& p : c.terminators) appendRing(p.visible ? vt : ht, p.point, radius);
    set(vh, vt, hh, ht, c.horizons.size() + c.terminators.size());
}

void ContourLayers::upload(const std::vector<TerrainLine>& lines, const Heightfield& f) {
    std::vector<glm::vec3> vh, vt, hh, ht;
    std::vector<glm::dvec3> world;
    for (const TerrainLine& l : lines) {
        // engine/terrain_mesh.h: cell (c, r)'s centre at ((c + 0.5) cx, (ny - r - 0.5) cy).
        world.clear();
        for (const glm::dvec3& p : l.points)
            world.emplace_back((p.x + 0.5) * f.cellX, (double(f.ny) - p.y - 0.5) * f.cellY, p.z);
        const bool horizon = l.kind == TerrainLineKind::Horizon;
        appendPolyline(horizon ? (l.visible ? vh : hh) : (l.visible ? vt : ht), world);
    }
    set(vh, vt, hh, ht, lines.size());
}

void ContourLayers::set(const Segments& vh, const Segments& vt, const Segments& hh, const Segments& ht,
                        std::size_t count) {
    visibleHorizons->upload(vh);
    visibleTerminators->upload(vt);
    hiddenHorizons->upload(hh);
    hiddenTerminators->upload(ht);
    count_ = count;
}

void ContourLayers::setZScale(float s) {
    for (SegmentsLayer* l : {visibleHorizons, visibleTerminators, hiddenHorizons, hiddenTerminators})
        l->options.zScale = s;
}

void ContourLayers::clear() { set({}, {}, {}, {}, 0); }

}  // namespace vantage::render
