#include "app/render/dynamics_layers.h"

#include <algorithm>
#include <cmath>

namespace vantage::render {

namespace {

const glm::vec4 kMagenta{0.92f, 0.12f, 0.78f, 1.0f};  // the velocity arrows
const glm::vec4 kOrange{1.0f, 0.45f, 0.0f, 1.0f};     // the static contours
constexpr float kSurfaceDepthBias = 6e-4f;  // a little more than the contours' own (contour_layers.cpp)

// A unit vector across v for the arrow heads: in the plane for 2D (z = 0), else across v and z
// (or x for a v along z).
glm::dvec3 sideOf(const glm::dvec3& v, bool planar) {
    if (planar) return glm::dvec3(-v.y, v.x, 0.0);
    glm::dvec3 s = glm::cross(v, glm::dvec3(0.0, 0.0, 1.0));
    if (glm::length(s) < 1e-6 * glm::length(v)) s = glm::cross(v, glm::dvec3(1.0, 0.0, 0.0));
    return s;
}

void appendRing(std::vector<glm::vec3>& out, glm::dvec2 c, double r) {
    const auto ring = circleSegments(glm::vec3(float(c.x), float(c.y), 0.0f), float(r), 20);
    out.insert(out.end(), ring.begin(), ring.end());
}

}  // namespace

double arrowScale(std::vector<double> speeds, double cell, double typicalCells) {
    speeds.erase(std::remove_if(speeds.begin(), speeds.end(), [](double s) { return !(s > 0.0) || !std::isfinite(s); }),
                 speeds.end());
    if (speeds.empty()) return 0.0;
    auto mid = speeds.begin() + std::ptrdiff_t(speeds.size() / 2);
    std::nth_element(speeds.begin(), mid, speeds.end());
    return typicalCells * cell / *mid;
}

void appendArrow(std::vector<glm::vec3>& out, const glm::dvec3& p, const glm::dvec3& v, double scale,
                 double maxLength, const glm::dvec3& side) {
    double len = glm::length(v) * scale;
    if (!(len > 0.0) || !std::isfinite(len)) return;
    len = std::min(len, maxLength);
    const glm::dvec3 dir = glm::normalize(v);
    const glm::dvec3 tip = p + len * dir;
    glm::dvec3 across = side - glm::dot(side, dir) * dir;
    across = glm::length(across) > 0.0 ? glm::normalize(across) : glm::dvec3(0.0);
    const double head = 0.28 * len;
    out.emplace_back(p);
    out.emplace_back(tip);
    for (double s : {1.0, -1.0}) {
        out.emplace_back(tip);
        out.emplace_back(tip - head * dir + s * 0.5 * head * across);
    }
}

std::vector<glm::vec3> velocityArrows(const Contours2& c, const ContourVelocities2& v, double cell, double minTypical) {
    std::vector<double> speeds;
    auto collect = [&](const std::vector<ContourPoint2>& pts, const std::vector<glm::dvec2>& vel) {
        for (std::size_t i = 0; i < pts.size() && i < vel.size(); ++i)
            if (pts[i].visible) speeds.push_back(glm::length(vel[i]));
    };
    collect(c.horizons, v.horizons);
    collect(c.terminators, v.terminators);
    const double typical = std::max(kArrowTypicalCells * cell, minTypical);
    const double scale = arrowScale(speeds, typical, 1.0);
    const double maxLength = typical * (kArrowMaxCells / kArrowTypicalCells);
    std::vector<glm::vec3> out;
    auto add = [&](const std::vector<ContourPoint2>& pts, const std::vector<glm::dvec2>& vel) {
        for (std::size_t i = 0; i < pts.size() && i < vel.size(); ++i) {
            if (!pts[i].visible) continue;
            const glm::dvec3 w(vel[i], 0.0);
            appendArrow(out, glm::dvec3(pts[i].point, 0.0), w, scale, maxLength, sideOf(w, true));
        }
    };
    add(c.horizons, v.horizons);
    add(c.terminators, v.terminators);
    return out;
}

std::vector<glm::vec3> velocityArrows(const Contours3& c, const ContourVelocities3& v, double cell) {
    // The points that get an arrow: along each visible curve, the first and then every point at
    // least kArrowSpacingCells from the last one chosen.
    struct Pick {
        glm::dvec3 p, v;
    };
    std::vector<Pick> picks;
    auto choose = [&](const std::vector<ContourCurve3>& curves, const std::vector<std::vector<glm::dvec3>>& vel) {
        for (std::size_t k = 0; k < curves.size() && k < vel.size(); ++k) {
            const ContourCurve3& curve = curves[k];
            if (!curve.visible) continue;
            bool any = false;
            glm::dvec3 last(0.0);
            for (std::size_t i = 0; i < curve.points.size() && i < vel[k].size(); ++i) {
                if (any && glm::length(curve.points[i] - last) < kArrowSpacingCells * cell) continue;
                picks.push_back({curve.points[i], vel[k][i]});
                last = curve.points[i];
                any = true;
            }
        }
    };
    choose(c.horizons, v.horizons);
    choose(c.terminators, v.terminators);
    std::vector<double> speeds;
    speeds.reserve(picks.size());
    for (const Pick& p : picks) speeds.push_back(glm::length(p.v));
    const double scale = arrowScale(speeds, cell);
    std::vector<glm::vec3> out;
    for (const Pick& p : picks) appendArrow(out, p.p, p.v, scale, kArrowMaxCells * cell, sideOf(p.v, false));
    return out;
}

// ---- labels ------------------------------------------------------------------------------------

void LabelsLayer::draw(const ViewContext& ctx) {
    const float s = ctx.pixelScale;
    const float textScale = 1.6f * s;
    const glm::vec2 vp(ctx.viewport);
    const glm::vec4 backing(0.05f, 0.06f, 0.09f, 0.72f);
    batch_.clear();
    float noteY = 10.0f * s;
    for (const Label& l : labels_) {
        const glm::vec2 size = OverlayBatch::textSize(l.text, textScale);
        glm::vec2 at;
        if (l.anchored) {
            const glm::vec4 clip = ctx.viewProj * glm::vec4(glm::vec3(l.world), 1.0f);
            if (!(clip.w > 0.0f)) continue;  // behind the eye
            const glm::vec2 ndc = glm::vec2(clip) / clip.w;
            const glm::vec2 px((ndc.x + 1.0f) * 0.5f * vp.x, (1.0f - ndc.y) * 0.5f * vp.y);
            at = px + glm::vec2(12.0f * s, -0.5f * size.y);
            if (at.x + size.x > vp.x - 8.0f * s) at.x = px.x - 12.0f * s - size.x;  // left of it at the right edge
        } else {
            at = glm::vec2(0.5f * (vp.x - size.x), noteY);
            noteY += size.y + 10.0f * s;
        }
        const glm::vec2 pad(5.0f * s, 3.0f * s);
        batch_.rect(at - pad, at + size + pad, backing);
        batch_.text(at, l.text, l.color, textScale);
    }
    batch_.draw(ctx);
}

// ---- the layers --------------------------------------------------------------------------------

DynamicsLayers::DynamicsLayers(LayerStack& stack, bool planar) {
    const float bias = planar ? 0.0f : kSurfaceDepthBias;
    velocities = &stack.add<SegmentsLayer>(
        "contour velocities",
        "Arrows on the visible horizons and terminators: their velocity by the horizon law (eq. 3.3 / 3.4) and "
        "the terminator law (eq. 3.6) for the observer's drag velocity; the median arrow is 3 cells long",
        LayerPass::Opaque, SegmentsLayer::Options{kMagenta, 2.0f, bias});
    staticContours = &stack.add<SegmentsLayer>(
        "static contours",
        "The static recomputation of the visible horizons and terminators (ContourSolver), thin orange over "
        "the advected ones, to compare (one more solve per frame while shown)",
        LayerPass::Opaque, SegmentsLayer::Options{kOrange, 1.25f, 2.0f * bias});
    staticContours->visible = false;
    emergence = &stack.add<LabelsLayer>(
        "emergence times",
        "Next to each hidden occluder: when it first becomes visible if the observer keeps its velocity (§3.6)");
    notes = &stack.add<LabelsLayer>("re-seed notes",
                                    "A short note when the advected contours are re-initialised from the static ones");
}

void DynamicsLayers::uploadVelocities(const Contours2& c, const ContourVelocities2& v, double cell, double minTypical) {
    velocities->upload(velocityArrows(c, v, cell, minTypical));
}

void DynamicsLayers::uploadVelocities(const Contours3& c, const ContourVelocities3& v, double cell) {
    velocities->upload(velocityArrows(c, v, cell));
}

void DynamicsLayers::uploadStatic(const Contours2& c, double radius) {
    std::vector<glm::vec3> segs;
    for (const ContourPoint2& p : c.horizons)
        if (p.visible) appendRing(segs, p.point, radius);
    for (const ContourPoint2& p : c.terminators)
        if (p.visible) appendRing(segs, p.point, radius);
    staticContours->upload(segs);
}

void DynamicsLayers::uploadStatic(const Contours3& c) {
    std::vector<std::vector<glm::dvec3>> lines;
    for (const ContourCurve3& k : c.horizons)
        if (k.visible) lines.push_back(k.points);
    for (const ContourCurve3& k : c.terminators)
        if (k.visible) lines.push_back(k.points);
    staticContours->upload(polylineSegments3(lines));
}

void DynamicsLayers::clear() {
    velocities->upload({});
    staticContours->upload({});
}

}  // namespace vantage::render
