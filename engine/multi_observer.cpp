#include "engine/multi_observer.h"

#include "engine/error.h"
#include "engine/parallel.h"
#include "engine/timing.h"

#include <algorithm>
#include <string>

namespace vantage {

namespace {

// count[i] += (psi[i] >= 0): one streaming pass (0.2 ms for the city's 893k nodes, a few percent of
// a sweep), split in contiguous blocks between threads only on very large grids: starting a
// thread per observer cost more than the pass on a loaded 2-core machine. 16-bit counters:
// the pass reads psi and half as many bytes of counts as a float count would take.
void accumulateVisible(const std::vector<float>& psi, std::vector<std::uint16_t>& count, int threads) {
    const std::size_t n = psi.size();
    constexpr std::size_t kMinPerThread = std::size_t(1) << 23;
    threads = int(std::clamp<std::size_t>(n / kMinPerThread, 1, std::size_t(std::max(threads, 1))));
    const float* p = psi.data();
    std::uint16_t* c = count.data();
    parallel::runThreads(threads, [&](int t) {
        const std::size_t lo = n * std::size_t(t) / std::size_t(threads);
        const std::size_t hi = n * std::size_t(t + 1) / std::size_t(threads);
        for (std::size_t i = lo; i < hi; ++i) c[i] = std::uint16_t(c[i] + (p[i] >= 0.0f ? 1 : 0));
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
    if (observers.size() > kMaxObservers)
        throw InputError("observers", "observers",
                         "at most " + std::to_string(kMaxObservers) + " at once, got " + std::to_string(observers.size()));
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
    counts_.assign(g.count(), 0);

    MultiObserverStats st;
    st.observerMs.reserve(observers.size());
    const int threads = solver_.threadCount();
    for (std::size_t k = 0; k < observers.size(); ++k) {
        const auto t0 = SteadyClock::now();
        // Algorithm 2.1 / 2.4 for this observer (the caller's psi for the first, when given).
        const Field<D>& psi = k == 0 && firstPsi ? *firstPsi : solver_.solve(phi, observers[k]);
        accumulateVisible(psi.values, counts_, threads);
        st.observerMs.push_back(msSince(t0));
    }
    // The float field (whole numbers: exact) and the counts of all / any, in one pass.
    count_.grid = g;
    count_.values.resize(g.count());
    const std::uint16_t k = std::uint16_t(observers.size());
    const std::uint16_t* c = counts_.data();
    float* out = count_.values.data();
    std::size_t all = 0, any = 0;
    for (std::size_t i = 0, n = counts_.size(); i < n; ++i) {
        out[i] = float(c[i]);
        all += c[i] == k ? 1u : 0u;
        any += c[i] != 0 ? 1u : 0u;
    }
    st.observers = observers.size();
    st.nodes = counts_.size();
    st.nodesAll = all;
    st.nodesAny = any;
    if (st.nodes > 0) {
        st.fractionAll = double(all) / double(st.nodes);
        st.fractionAny = double(any) / double(st.nodes);
        st.fractionNone = double(st.nodes - any) / double(st.nodes);
    }
    st.solveMs = msSince(start);
    stats_ = std::move(st);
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
