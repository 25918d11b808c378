// Tests of the engine's input checks (checkOptions and checkObserverCell in engine/terrain.h,
// checkObserver and checkOptions in engine/visibility.h): every error path, the field each names
// (InputError::field), the name/reason split, and the messages' precision (engine/format.h).
#include "engine/error.h"
#include "engine/format.h"
#include "engine/terrain.h"
#include "engine/visibility.h"
#include "tests/engine/input_error_of.h"

#include <doctest/doctest.h>

#include <cmath>
#include <functional>
#include <limits>
#include <string>

using namespace vantage;
using testing::inputErrorOf;

namespace {

Heightfield flat(int nx, int ny) {
    Heightfield h;
    h.nx = nx;
    h.ny = ny;
    h.z.assign(h.count(), 0.0f);
    return h;
}

}  // namespace

TEST_CASE("checkOptions (viewshed): each bad option names its member, reason and what() agree") {
    const double nan = std::numeric_limits<double>::quiet_NaN();
    const double inf = std::numeric_limits<double>::infinity();
    CHECK_NOTHROW(checkOptions(ViewshedOptions{}));
    struct Case {
        std::function<void(ViewshedOptions&)> spoil;
        const char* field;
        const char* name;
    };
    const Case cases[] = {
        {[&](ViewshedOptions& o) { o.observerHeight = nan; }, "observerHeight", "observer height"},
        {[&](ViewshedOptions& o) { o.targetHeight = inf; }, "targetHeight", "target height"},
        {[&](ViewshedOptions& o) { o.maxDistance = nan; }, "maxDistance", "maximum distance"},
        {[&](ViewshedOptions& o) { o.maxDistance = -5; }, "maxDistance", "maximum distance"},
        {[&](ViewshedOptions& o) { o.curvatureCoefficient = -inf; }, "curvatureCoefficient", "curvature coefficient"},
        {[&](ViewshedOptions& o) { o.sweepLines = 0; }, "sweepLines", "sweep lines"},
        {[&](ViewshedOptions& o) { o.sweepLines = 65; }, "sweepLines", "sweep lines"},
        {[&](ViewshedOptions& o) { o.threads = -1; }, "threads", "threads"},
    };
    for (const Case& c : cases) {
        ViewshedOptions o;
        c.spoil(o);
        const InputError e = inputErrorOf([&] { checkOptions(o); });
        CAPTURE(e.what());
        CHECK(e.field == c.field);
        CHECK(std::string(e.what()) == std::string(c.name) + ": " + e.reason);
        CHECK(e.reason.rfind("expected ", 0) == 0);
        // computeViewshed refuses the same options with the same error.
        const InputError s = inputErrorOf([&] { computeViewshed(flat(4, 4), {1, 1}, o); });
        CHECK(s.field == e.field);
        CHECK(std::string(s.what()) == e.what());
    }
    // Negative heights are allowed (a target below ground), and so is no curvature.
    ViewshedOptions below;
    below.targetHeight = -3;
    below.observerHeight = -1;
    below.curvatureCoefficient = 0;
    CHECK_NOTHROW(checkOptions(below));
    // The reason carries the value refused.
    ViewshedOptions far;
    far.maxDistance = -5;
    CHECK(inputErrorOf([&] { checkOptions(far); }).reason ==
          "expected 0 (unlimited) or a positive distance in metres, got -5");
}

TEST_CASE("checkObserverCell: outside the raster on each side, nodata, and valid cells pass") {
    Heightfield h = flat(10, 5);
    h.z[h.index(3, 3)] = std::numeric_limits<float>::quiet_NaN();
    for (glm::ivec2 c : {glm::ivec2(-1, 2), glm::ivec2(10, 2), glm::ivec2(2, -1), glm::ivec2(2, 5)}) {
        const InputError e = inputErrorOf([&] { checkObserverCell(h, c); });
        CHECK(e.field == "observer");
        CHECK(std::string(e.what()) == "observer cell (" + std::to_string(c.x) + ", " + std::to_string(c.y) +
                                           ") is outside the raster (10 x 5 cells: columns 0 .. 9, rows 0 .. 4)");
    }
    const InputError nodata = inputErrorOf([&] { checkObserverCell(h, {3, 3}); });
    CHECK(nodata.field == "observer");
    CHECK(std::string(nodata.what()) == "observer cell (3, 3) is nodata; the observer must stand on a valid cell");
    CHECK(nodata.reason == nodata.what());
    for (glm::ivec2 c : {glm::ivec2(0, 0), glm::ivec2(9, 4), glm::ivec2(3, 2)}) CHECK_NOTHROW(checkObserverCell(h, c));
    // computeViewshed makes the same check.
    CHECK(inputErrorOf([&] { computeViewshed(h, {3, 3}, ViewshedOptions{}); }).field == "observer");
}

TEST_CASE("checkObserver: not finite, outside, inside an occluder, messages at the grid's precision") {
    // A unit square on 97 nodes (spacing 1/96 = 0.0104: 4 decimals), a disc of radius 0.2 at the centre.
    const Grid<2> g = Grid<2>::fromDomain({0.0, 0.0}, {1.0, 1.0}, {97, 97});
    Occluders<2> occ;
    occ.primitives.push_back(Ball<2>{{0.5, 0.5}, 0.2});
    Field<2> phi(g);
    for (std::size_t i = 0; i < g.count(); ++i) phi[i] = float(occ.phi(g.node(g.coord(i))));

    const InputError nan = inputErrorOf([&] { checkObserver<2>(phi, {std::nan(""), 0.5}); });
    CHECK(nan.field == "observer");
    CHECK(std::string(nan.what()) == "observer: coordinate 0 is not a finite number");

    const InputError out = inputErrorOf([&] { checkObserver<2>(phi, {1.5, 0.25}); });
    CHECK(out.field == "observer");
    CHECK(std::string(out.what()) == "observer (1.5, 0.25) is outside the domain (0, 0) .. (1, 1)");

    // 0.608733501 on this grid is written 0.6087; phi there (sampled) is negative.
    const InputError in = inputErrorOf([&] { checkObserver<2>(phi, {0.608733501, 0.362868615}); });
    CHECK(in.field == "observer");
    const double p = phi.sample({0.608733501, 0.362868615});
    REQUIRE(p < 0.0);
    CHECK(std::string(in.what()) == "observer (0.6087, 0.3629) is inside an occluder (phi = " + formatNumber(p, 4) +
                                        " < 0); move it into free space");
    // The exact method's check (the occluders' own phi) gives the same verdicts.
    CHECK(inputErrorOf([&] { checkObserver<2>(g, occ, {1.5, 0.25}); }).what() == std::string(out.what()));
    const InputError inExact = inputErrorOf([&] { checkObserver<2>(g, occ, {0.608733501, 0.362868615}); });
    CHECK(std::string(inExact.what()).rfind("observer (0.6087, 0.3629) is inside an occluder (phi = -", 0) == 0);
    CHECK_NOTHROW(checkObserver<2>(phi, {0.1, 0.1}));
    CHECK_NOTHROW(checkObserver<2>(g, occ, {0.1, 0.1}));
    // The solvers make the same checks.
    CHECK(inputErrorOf([&] { computeVisibility<2>(phi, {1.5, 0.25}); }).field == "observer");
    CHECK(inputErrorOf([&] { exactVisibility<2>(g, occ, {0.6, 0.4}); }).field == "observer");
}

TEST_CASE("checkOptions (sweep): negative threads is refused by name, the solver checks it too") {
    SweepOptions o;
    CHECK_NOTHROW(checkOptions(o));
    o.threads = -2;
    const InputError e = inputErrorOf([&] { checkOptions(o); });
    CHECK(e.field == "threads");
    CHECK(std::string(e.what()) == "threads: " + e.reason);
    const Grid<2> g = Grid<2>::fromDomain({0.0, 0.0}, {1.0, 1.0}, {9, 9});
    Field<2> phi(g);
    for (std::size_t i = 0; i < g.count(); ++i) phi[i] = 1.0f;
    CHECK(inputErrorOf([&] { computeVisibility<2>(phi, {0.5, 0.5}, o); }).field == "threads");
    // The method parsers name their field too.
    CHECK(inputErrorOf([] { parseMethod("raytrace"); }).field == "method");
    CHECK(inputErrorOf([] { parseViewshedMethod("fast"); }).field == "method");
}

TEST_CASE("formatNumber, formatPoint, decimalsForSpacing") {
    CHECK(decimalsForSpacing(0.0104) == 4);
    CHECK(decimalsForSpacing(0.01) == 4);
    CHECK(decimalsForSpacing(1.0) == 2);
    CHECK(decimalsForSpacing(30.0) == 1);
    CHECK(decimalsForSpacing(1000.0) == 0);
    CHECK(decimalsForSpacing(1e-30) == 15);
    CHECK(decimalsForSpacing(0.0) == -1);
    CHECK(decimalsForSpacing(std::nan("")) == -1);
    CHECK(formatNumber(0.608733501, 4) == "0.6087");
    CHECK(formatNumber(0.5, 4) == "0.5");
    CHECK(formatNumber(2.0, 4) == "2");
    CHECK(formatNumber(-0.00001, 2) == "-0.00001");  // non-zero never reads 0
    CHECK(formatNumber(-0.00816256, 4) == "-0.0082");
    CHECK(formatNumber(-0.0000004, 0) == "-0.0000004");
    CHECK(formatNumber(0.0, 3) == "0");
    CHECK(formatNumber(-1e-20 * 0.0, 3) == "0");
    CHECK(formatNumber(1234.5678, 1) == "1234.6");
    CHECK(formatNumber(0.608733501) == "0.608733501");
    CHECK(formatNumber(std::nan("")) == "nan");
    CHECK(formatNumber(-std::numeric_limits<double>::infinity(), 2) == "-inf");
    CHECK(formatPoint({0.608733501, 0.362868615, 0.0137264681}, 3, 4) == "(0.6087, 0.3629, 0.0137)");
    CHECK(formatPoint({1.5, 0.5, 9.0}, 2) == "(1.5, 0.5)");
}
