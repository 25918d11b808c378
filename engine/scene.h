// A scene: a domain, a grid resolution, occluders (analytic primitives and heightfields) and a
// vantage point, in 2D or 3D. Built in code (engine/default_scene.h) or read from a JSON scene file
// (engine/io/scene.h, which also writes it back).
#pragma once

#include "engine/bending_rays.h"
#include "engine/grid.h"
#include "engine/level_set.h"

#include <glm/glm.hpp>

#include <cstddef>
#include <string>

namespace vantage {

struct Scene {
    int dimension = 3;                         // 2 or 3
    glm::dvec3 domainMin{0.0}, domainMax{1.0};  // z unused in 2D
    glm::ivec3 resolution{129};                 // nodes per axis (z unused in 2D)
    Occluders<2> occluders2;                    // used when dimension == 2
    Occluders<3> occluders3;                    // used when dimension == 3
    glm::dvec3 observer{0.5};                   // z unused in 2D
    std::string source = "<default>";           // file name (or "<default>") for messages
    std::string description;                    // free text from the file, may be empty
    RayField rays;                              // "rays": straight unless the file bends them

    // Grid<D>::fromDomain(domain, resolution). D must equal `dimension`; throws InputError
    // (prefixed with `source`) on a degenerate domain or resolution.
    template <int D>
    Grid<D> grid() const;

    // The first D components, and the occluders of dimension D.
    template <int D>
    typename Grid<D>::Vec observerVec() const;
    template <int D>
    const Occluders<D>& occluders() const {
        if constexpr (D == 2) return occluders2;
        else return occluders3;
    }
    std::size_t occluderCount() const {
        return dimension == 2 ? occluders2.count() : occluders3.count();
    }
    std::size_t nodeCount() const;  // product of the resolution over the used axes
};

}  // namespace vantage
