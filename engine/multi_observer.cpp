#include "engine/multi_observer.h"

#include "engine/error.h"
#include "engine/parallel.h"
#include "engine/timing.h"

#include <algorithm>
#include <string>

namespace vantage {

namespace {

// count[i] += (psi[i] >= 0): one streaming pass, split in contiguous blocks between threads on
// large grids (on small ones the threads' start would cost more than the pass).
void accumulateVisible(const std::vector<float>& psi, std::vector<float>& count, int threads) {
    const std::size_t n = psi.size();
    constexpr std::size_t kMinPerThread = std::size_t(1) << 18;
    threads = int(std::clamp<std::size_t>(n / kMinPerThread, 1, std::size_t(std::max(threads, 1))));
    const float* p = psi.data();
    float* c = count.data();
    parallel::runThreads(threads, [&](int t) {
        const std::size_t lo = n * std::size_t(t) / std::size_t(threads);
        const std::size_t hi = n * std::size_t(t + 1) / std::size_t(threads);
        for (std::size_t i = lo; i < hi; ++i) c[i] += p[i] >= 0.0f ? 1.0f : 0.0f;
    });
}

}  // namespace

template <int D>
MultiObserverStats countStats(const Field<D>& count, std::size_t observers) {
    MultiObserverStats s;
    s.observers = observers;
    s.nodes = count.values.size();
    for (float c : count.values) {
        s.nodesAll += seenByAll(c, observers) ? 1u : 0u;
        s.nodesAny += seenByAny(c) ? 1u : 0u;
    }
    if (s.nodes > 0) {
        s.fractionAll = double(s.nodesAll) / double(s.nodes);
        s.fractionAny = double(s.nodesAny) / double(s.nodes);
        s.fractionNone = double(s.nodes - s.nodesAny) / double(s.nodes);
    }
    return s;
}

template <int D>
MultiObserverSolver<D>::MultiObserverSolver(SweepOptions options) : solver_(options) {}

template <int D>
const Field<D>& MultiObserverSolver<D>::solve(const Field<D>& phi, const std::vector<Vec>& observers,
                                              const Field<D>* firstPsi) {
    if (observers.empty()) throw InputError("observers", "observers", "no observers given");
    if (phi.values.size() != phi.grid.count()) throw InputError("phi: field size does not match its grid", "phi");
    checkOptions(solver_.options());
    if (firstPsi && (firstPsi->grid.n != phi.grid.n || firstPsi->values.size() != phi.values.size()))
        throw InputError("first psi: field size does not match phi's grid", "phi");
    // All observers first: a bad one (say the last) fails before any sweep.
    for (std::size_t k = 0; k < observers.size(); ++k) {
        try {
            checkObserver<D>(phi, observers[k]);
        } catch (const InputError& e) {
            throw InputError("observers",
                             "observer " + std::to_string(k + 1) + " of " + std::to_string(observers.size()), e.what());
        }
    }

    const auto start = SteadyClock::now();
    const Grid<D>& g = phi.grid;
    if (count_.grid.n != g.n || count_.values.size() != g.count()) count_.values.resize(g.count());
    std::fill(count_.values.begin(), count_.values.end(), 0.0f);
    count_.grid = g;

    MultiObserverStats st;
    st.observerMs.reserve(observers.size());
    const int threads = solver_.threadCount();
    for (std::size_t k = 0; k < observers.size(); ++k) {
        const auto t0 = SteadyClock::now();
        // Algorithm 2.1 / 2.4 for this observer (the caller's psi for the first, when given).
        const Field<D>& psi = k == 0 && firstPsi ? *firstPsi : solver_.solve(phi, observers[k]);
        accumulateVisible(psi.values, count_.values, threads);
        st.observerMs.push_back(msSince(t0));
    }
    const double solveMs = msSince(start);
    MultiObserverStats counted = countStats<D>(count_, observers.size());
    counted.observerMs = std::move(st.observerMs);
    counted.solveMs = solveMs;
    stats_ = std::move(counted);
    return count_;
}

template <int D>
Field<D> computeObserverCount(const Field<D>& phi, const std::vector<typename Grid<D>::Vec>& observers,
                              SweepOptions options) {
    MultiObserverSolver<D> s(options);
    s.solve(phi, observers);
    return s.count();
}

template MultiObserverStats countStats<2>(const Field<2>&, std::size_t);
template MultiObserverStats countStats<3>(const Field<3>&, std::size_t);
template class MultiObserverSolver<2>;
template class MultiObserverSolver<3>;
template Field<2> computeObserverCount<2>(const Field<2>&, const std::vector<Grid<2>::Vec>&, SweepOptions);
template Field<3> computeObserverCount<3>(const Field<3>&, const std::vector<Grid<3>::Vec>&, SweepOptions);

}  // namespace vantage
