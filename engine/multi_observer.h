// Several observers at once (Oberman & Salvador 2020 study this "multiple observer" visibility):
// for observers x_1 .. x_K, per node x
//
//     count(x) = #{ k : psi_k(x) >= 0 }      psi_k the visibility function of x_k (eq. 2.2)
//     all(x)   = count(x) == K               seen by every observer (the intersection of the
//                                            visible sets)
//     any(x)   = count(x) > 0                seen by at least one (their union)
//
// MultiObserverSolver runs one sweep per observer with one reused VisibilitySolver and adds each
// sweep's visible set into the count field as it goes, so the memory is phi, one psi and the
// count (not K psi fields) and the cost is K single solves plus one pass over the nodes per
// observer (the accumulation, threaded like the sweep).
#pragma once

#include "engine/grid.h"
#include "engine/visibility.h"

#include <cstddef>
#include <cstdint>
#include <vector>

namespace vantage {

struct MultiObserverStats {
    std::size_t observers = 0;     // K
    std::size_t nodes = 0;
    std::size_t nodesAll = 0;      // count == K
    std::size_t nodesAny = 0;      // count > 0
    double fractionAll = 0.0;      // nodesAll / nodes
    double fractionAny = 0.0;      // nodesAny / nodes
    double fractionNone = 0.0;     // 1 - fractionAny: seen by no observer
    std::vector<double> observerMs;  // per observer: its sweep and its accumulation
    double solveMs = 0.0;          // all observers together
};

// The fractions of a count field for K observers (count values are whole numbers 0 .. K).
template <int D>
MultiObserverStats countStats(const Field<D>& count, std::size_t observers);

template <int D>
class MultiObserverSolver {
public:
    using Vec = typename Grid<D>::Vec;
    explicit MultiObserverSolver(SweepOptions options = {});

    // count(x) on phi's grid (as floats: whole numbers 0 .. K, exact; the volume writers and the
    // GPU take float fields). Every observer is checked first (checkObserver), so a bad one fails
    // before any sweep: InputError "observer K of N: <checkObserver's message>", field "observers".
    // An empty list is an InputError too. Returns the solver's buffer, valid until the next solve.
    // firstPsi: psi of observers[0], already solved by the caller (the viewer's frame solves its
    // current observer anyway): counted, not swept again, so K observers cost K sweeps in all.
    const Field<D>& solve(const Field<D>& phi, const std::vector<Vec>& observers, const Field<D>* firstPsi = nullptr);

    const Field<D>& count() const { return count_; }
    // The last solve's fractions and per-observer times.
    const MultiObserverStats& stats() const { return stats_; }
    // The last observer's psi (the solver's buffer).
    const Field<D>& lastPsi() const { return solver_.psi(); }

    const SweepOptions& options() const { return solver_.options(); }
    void setOptions(const SweepOptions& o) { solver_.setOptions(o); }
    int threadCount() const { return solver_.threadCount(); }

    static constexpr std::size_t kMaxObservers = 65535;  // (16-bit counters)

private:
    VisibilitySolver<D> solver_;
    std::vector<std::uint16_t> counts_;  // accumulated per sweep, copied into count_ at the end
    Field<D> count_;
    MultiObserverStats stats_;
};

// One-off: the count field of `observers`.
template <int D>
Field<D> computeObserverCount(const Field<D>& phi, const std::vector<typename Grid<D>::Vec>& observers,
                              SweepOptions options = {});

// Seen by all / by at least one at a node of a count field for K observers.
inline bool seenByAll(float count, std::size_t observers) { return count >= float(observers) - 0.5f; }
inline bool seenByAny(float count) { return count > 0.5f; }

}  // namespace vantage
