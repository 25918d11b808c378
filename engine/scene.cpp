#include "engine/scene.h"

#include "engine/error.h"

#include <algorithm>
#include <stdexcept>
#include <string>

namespace vantage {

template <int D>
Grid<D> Scene::grid() const {
    if (dimension != D)
        throw std::logic_error("Scene::grid<" + std::to_string(D) + ">() on a " +
                               std::to_string(dimension) + "D scene");
    typename Grid<D>::Vec lo, hi;
    typename Grid<D>::IVec n;
    for (int a = 0; a < D; ++a) {
        lo[a] = domainMin[a];
        hi[a] = domainMax[a];
        n[a] = resolution[a];
    }
    try {
        return Grid<D>::fromDomain(lo, hi, n);
    } catch (const std::invalid_argument& e) {
        throw InputError(source + ": " + e.what());
    }
}

template <int D>
typename Grid<D>::Vec Scene::observerVec() const {
    typename Grid<D>::Vec v;
    for (int a = 0; a < D; ++a) v[a] = observer[a];
    return v;
}

std::size_t Scene::nodeCount() const {
    std::size_t n = 1;
    for (int a = 0; a < dimension; ++a) n *= std::size_t(std::max(resolution[a], 0));
    return n;
}

template Grid<2> Scene::grid<2>() const;
template Grid<3> Scene::grid<3>() const;
template Grid<2>::Vec Scene::observerVec<2>() const;
template Grid<3>::Vec Scene::observerVec<3>() const;

}  // namespace vantage
