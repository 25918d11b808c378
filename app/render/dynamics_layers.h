// The layers of the contours' dynamics (paper §3.2-3.6, issue #10), in the scene mode:
//
//   contour velocities   arrows on the visible horizons and terminators: each the velocity of
//                        its point by the horizon law (eq. 3.3 / 3.4) or the terminator law
//                        (eq. 3.6) for the observer's drag velocity (FrameResult::velocities2/3).
//                        Length: velocity x scale, the scale chosen per frame so that the median
//                        arrow (over the non-zero velocities shown) is kArrowTypicalCells grid
//                        cells long; none is drawn longer than kArrowMaxCells (a point near a
//                        singularity, where the laws blow up, would otherwise cross the view).
//                        3D: one arrow every kArrowSpacingCells along each curve; 2D: the median
//                        at least 2.5 radii of the points' rings (which would hide it). Magenta.
//   static contours      the static recomputation (ContourSolver, FrameResult::staticContours2/3)
//                        drawn thin and orange over the advected ones, to compare; off by default
//                        (the engine computes it only while shown: one more solve).
//   emergence times      screen-space labels next to the hidden occluders: the predicted time at
//                        which each first becomes visible if the observer keeps its velocity
//                        (engine/emergence.h, §3.6); nothing while the observer is still.
//   re-seed notes        a short note at the top of the view when the advected contours were
//                        re-initialised from the static ones (the cause, the drift).
//
// The 2D points are arrows in the plane; the 3D arrows carry the depth bias of the contour curves
// (contour_layers.h), so the surface they lie on never covers them.
#pragma once

#include "app/render/overlay.h"
#include "app/render/scene_layers.h"
#include "engine/contours.h"
#include "engine/tracking.h"

#include <glm/glm.hpp>

#include <string>
#include <vector>

namespace vantage::render {

inline constexpr double kArrowTypicalCells = 3.0;  // the median arrow's length, in grid cells
inline constexpr double kArrowMaxCells = 9.0;      // no arrow longer than this
inline constexpr double kArrowSpacingCells = 2.5;  // 3D: arrows this far apart along a curve

// GL-free helpers (tests).
// The scale (length per unit of velocity) that makes the median of the non-zero speeds
// `typicalCells` cells of size `cell` long; 0 when every speed is 0.
double arrowScale(std::vector<double> speeds, double cell, double typicalCells = kArrowTypicalCells);
// Segments of one arrow from p along v * scale (shaft and a two-stroke head, 25 % of the length,
// in the plane of v and `side`), its length clamped to maxLength. Nothing for a zero vector.
void appendArrow(std::vector<glm::vec3>& out, const glm::dvec3& p, const glm::dvec3& v, double scale,
                 double maxLength, const glm::dvec3& side);
// The arrows of the visible contours (2D: z = 0), scaled as above. cell: the grid spacing.
// 2D: the median arrow is at least minTypical long (the viewer: 2.5 radii of the points' rings,
// so that an arrow leaves its ring on fine grids), none longer than 3 times the median.
std::vector<glm::vec3> velocityArrows(const Contours2& c, const ContourVelocities2& v, double cell,
                                      double minTypical = 0.0);
std::vector<glm::vec3> velocityArrows(const Contours3& c, const ContourVelocities3& v, double cell);

// Screen-space text labels: at a world point (projected with the view), or at the top of the view.
class LabelsLayer : public ViewLayer {
public:
    struct Label {
        std::string text;
        glm::dvec3 world{0.0};
        bool anchored = true;  // false: a line at the top centre of the view
        glm::vec4 color{1.0f, 1.0f, 1.0f, 1.0f};
    };
    LabelsLayer(std::string name, std::string description)
        : name_(std::move(name)), description_(std::move(description)) {}
    void set(std::vector<Label> labels) { labels_ = std::move(labels); }
    const std::vector<Label>& labels() const { return labels_; }

    std::string_view name() const override { return name_; }
    std::string_view description() const override { return description_; }
    LayerPass pass() const override { return LayerPass::Overlay; }
    bool hasData() const override { return !labels_.empty(); }
    void draw(const ViewContext& ctx) override;

private:
    std::string name_, description_;
    std::vector<Label> labels_;
    OverlayBatch batch_;
};

class DynamicsLayers {
public:
    // Registers the four layers in `stack` (drawing order: where this is called). planar: 2D.
    DynamicsLayers(LayerStack& stack, bool planar);

    void uploadVelocities(const Contours2& c, const ContourVelocities2& v, double cell, double minTypical = 0.0);
    void uploadVelocities(const Contours3& c, const ContourVelocities3& v, double cell);
    // The static contours, visible ones (2D: rings of `radius`).
    void uploadStatic(const Contours2& c, double radius);
    void uploadStatic(const Contours3& c);
    void clear();  // velocities and static contours

    SegmentsLayer* velocities = nullptr;
    SegmentsLayer* staticContours = nullptr;
    LabelsLayer* emergence = nullptr;
    LabelsLayer* notes = nullptr;
};

}  // namespace vantage::render
