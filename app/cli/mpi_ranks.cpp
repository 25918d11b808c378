// MPI ranks for the command line (app/cli/mpi_ranks.h). The MPI calls are compiled only with
// VANTAGE_HAVE_MPI (CMake VANTAGE_MPI); without it every function below is its one-rank fallback.
#include "app/cli/mpi_ranks.h"

#include "app/cli/common.h"
#include "app/cli/viewshed.h"

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <iostream>
#include <new>
#include <optional>
#include <ostream>
#include <streambuf>
#include <thread>

#ifdef VANTAGE_HAVE_MPI
#include <mpi.h>
#endif

namespace vantage::cli {

namespace {

bool envSet(const char* name) {
    const char* v = std::getenv(name);
    return v && *v;
}

#ifdef VANTAGE_HAVE_MPI
bool gMpiActive = false;  // MPI_Init_thread succeeded in this process (MpiSession)

// Waits for a non-blocking collective by polling with short sleeps: a rank that finished its
// block early does not spin on a core that a rank still computing could use (Open MPI's blocking
// collectives busy-poll; on a node with as many ranks as cores that would slow the laggard).
void waitSleeping(MPI_Request& req) {
    int done = 0;
    MPI_Test(&req, &done, MPI_STATUS_IGNORE);
    while (!done) {
        std::this_thread::sleep_for(std::chrono::milliseconds(1));
        MPI_Test(&req, &done, MPI_STATUS_IGNORE);
    }
}
#endif

// A stream that discards everything (stdout of ranks other than 0).
struct NullBuffer : std::streambuf {
    int overflow(int c) override { return c == traits_type::eof() ? 0 : c; }
};

}  // namespace

bool launchedByMpiLauncher() {
    return envSet("OMPI_COMM_WORLD_SIZE") || envSet("PMI_SIZE") || envSet("PMIX_RANK");
}

bool mpiBuiltIn() {
#ifdef VANTAGE_HAVE_MPI
    return true;
#else
    return false;
#endif
}

MpiSession::MpiSession([[maybe_unused]] int& argc, [[maybe_unused]] char**& argv) {
#ifdef VANTAGE_HAVE_MPI
    if (!launchedByMpiLauncher()) return;
    int provided = 0;
    if (MPI_Init_thread(&argc, &argv, MPI_THREAD_FUNNELED, &provided) == MPI_SUCCESS) gMpiActive = true;
#else
    // Started by mpirun -np N > 1 but built without MPI: every process would do all of the work
    // (and write the same files): say so once (the launcher's rank 0).
    const char* n = std::getenv("OMPI_COMM_WORLD_SIZE");
    const char* r = std::getenv("OMPI_COMM_WORLD_RANK");
    if (n && std::atoi(n) > 1 && (!r || std::atoi(r) == 0))
        std::cerr << "vantage: warning: started by an MPI launcher with " << n
                  << " processes, but built without MPI (VANTAGE_MPI=OFF): each process does all of the work\n";
#endif
}

MpiSession::~MpiSession() {
#ifdef VANTAGE_HAVE_MPI
    if (gMpiActive) {
        MPI_Finalize();
        gMpiActive = false;
    }
#endif
}

int mpiRank() {
#ifdef VANTAGE_HAVE_MPI
    if (gMpiActive) {
        int r = 0;
        MPI_Comm_rank(MPI_COMM_WORLD, &r);
        return r;
    }
#endif
    return 0;
}

int mpiSize() {
#ifdef VANTAGE_HAVE_MPI
    if (gMpiActive) {
        int s = 1;
        MPI_Comm_size(MPI_COMM_WORLD, &s);
        return s;
    }
#endif
    return 1;
}

int mpiLocalSize() {
    if (mpiSize() == 1) return 1;
    const char* v = std::getenv("OMPI_COMM_WORLD_LOCAL_SIZE");
    const int n = v ? std::atoi(v) : 0;
    return n > 0 ? n : 1;
}

void ranksAgree([[maybe_unused]] const std::string* failure) {
#ifdef VANTAGE_HAVE_MPI
    const int size = mpiSize();
    if (size == 1) return;
    const int rank = mpiRank();
    // The lowest failing rank (size: none) ...
    int mine = failure ? rank : size, first = size;
    MPI_Request req;
    MPI_Iallreduce(&mine, &first, 1, MPI_INT, MPI_MIN, MPI_COMM_WORLD, &req);
    waitSleeping(req);
    if (first == size) return;
    // ... sends its message to all.
    std::string msg = rank == first ? *failure : std::string();
    unsigned long long len = msg.size();
    MPI_Bcast(&len, 1, MPI_UNSIGNED_LONG_LONG, first, MPI_COMM_WORLD);
    msg.resize(std::size_t(len));
    if (len > 0) MPI_Bcast(msg.data(), int(len), MPI_CHAR, first, MPI_COMM_WORLD);
    throw RanksError(first == 0 ? msg : "rank " + std::to_string(first) + ": " + msg, first);
#endif
}

RankBlock rankBlock(std::size_t count, int rank, int size) {
    const std::size_t n = std::size_t(std::max(size, 1)), r = std::size_t(std::clamp(rank, 0, int(n) - 1));
    const std::size_t base = count / n, extra = count % n;
    RankBlock b;
    b.begin = r * base + std::min(r, extra);
    b.end = b.begin + base + (r < extra ? 1 : 0);
    return b;
}

std::vector<int> rankBlockSizes(std::size_t count, int size) {
    std::vector<int> sizes;
    for (int r = 0; r < std::max(size, 1); ++r) {
        const RankBlock b = rankBlock(count, r, size);
        sizes.push_back(int(b.end - b.begin));
    }
    return sizes;
}

void ranksSumToRoot([[maybe_unused]] std::vector<std::uint32_t>& counts) {
#ifdef VANTAGE_HAVE_MPI
    if (mpiSize() == 1) return;
    const bool root = mpiRank() == 0;
    // MPI counts are int: large rasters go in chunks.
    constexpr std::size_t kChunk = std::size_t(1) << 28;
    for (std::size_t at = 0; at < counts.size(); at += kChunk) {
        const int n = int(std::min(kChunk, counts.size() - at));
        if (root)
            MPI_Reduce(MPI_IN_PLACE, counts.data() + at, n, MPI_UINT32_T, MPI_SUM, 0, MPI_COMM_WORLD);
        else
            MPI_Reduce(counts.data() + at, nullptr, n, MPI_UINT32_T, MPI_SUM, 0, MPI_COMM_WORLD);
    }
#endif
}

void ranksGatherRectsToRoot([[maybe_unused]] const std::vector<RankRect>& rects,
                            [[maybe_unused]] const std::vector<std::uint8_t>& mine,
                            [[maybe_unused]] std::vector<std::uint8_t>& full, [[maybe_unused]] int nx) {
#ifdef VANTAGE_HAVE_MPI
    const int size = mpiSize();
    if (size == 1) return;
    const int rank = mpiRank();
    // In chunks of rows: an MPI count (and a datatype's size) is an int.
    const auto chunkRows = [](const RankRect& r) {
        return std::max(1, int(std::min<std::size_t>(std::size_t(r.rows), (std::size_t(1) << 30) / std::size_t(std::max(r.cols, 1)))));
    };
    if (rank != 0) {
        const RankRect& r = rects[std::size_t(rank)];
        if (r.cells() == 0) return;
        const int step = chunkRows(r);
        for (int at = 0, tag = 0; at < r.rows; at += step, ++tag) {
            const int n = std::min(step, r.rows - at);
            MPI_Send(mine.data() + std::size_t(at) * std::size_t(r.cols), n * r.cols, MPI_BYTE, 0, tag, MPI_COMM_WORLD);
        }
        return;
    }
    for (int src = 1; src < size; ++src) {
        const RankRect& r = rects[std::size_t(src)];
        if (r.cells() == 0) continue;
        const int step = chunkRows(r);
        for (int at = 0, tag = 0; at < r.rows; at += step, ++tag) {
            const int n = std::min(step, r.rows - at);
            MPI_Datatype rows;  // n rows of r.cols bytes, nx apart
            MPI_Type_vector(n, r.cols, nx, MPI_BYTE, &rows);
            MPI_Type_commit(&rows);
            std::uint8_t* dst = full.data() + std::size_t(r.row0 + at) * std::size_t(nx) + std::size_t(r.col0);
            MPI_Recv(dst, 1, rows, src, tag, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
            MPI_Type_free(&rows);
        }
    }
#endif
}

std::vector<double> ranksGatherToRoot(double value) {
#ifdef VANTAGE_HAVE_MPI
    const int size = mpiSize();
    if (size > 1) {
        const bool root = mpiRank() == 0;
        std::vector<double> all(root ? std::size_t(size) : 0);
        MPI_Gather(&value, 1, MPI_DOUBLE, root ? all.data() : nullptr, 1, MPI_DOUBLE, 0, MPI_COMM_WORLD);
        return all;
    }
#endif
    return {value};
}

int runViewshedOnRanks(const ViewshedCommandOptions& opts, std::ostream& out, std::ostream& err) {
    if (mpiSize() == 1) return runViewshed(opts, out, err);
    const bool root = mpiRank() == 0;
    NullBuffer discard;
    std::ostream quiet(&discard);
    std::optional<std::string> failure;
    int rc = kExitInputError;
    try {
        ViewshedCommandOptions o = opts;
        // --threads 0 (all hardware threads) shares this node's threads among its ranks.
        if (o.threads == 0) {
            const int hw = int(std::max(1u, std::thread::hardware_concurrency()));
            o.threads = std::max(1, hw / mpiLocalSize());
        }
        rc = runViewshed(o, root ? out : quiet, err);
    } catch (const RanksError&) {
        // Agreed inside runViewshed: every rank has it.
        if (root) throw;
        return kExitInputError;
    } catch (const std::bad_alloc&) {
        failure = "out of memory";
    } catch (const std::exception& e) {
        failure = e.what();
    } catch (...) {
        failure = "unknown internal error";
    }
    // The last agreement: the ranks that succeeded wait here for rank 0's write; a rank that
    // failed anywhere above meets the others in the agreement they are waiting in.
    try {
        ranksAgree(failure ? &*failure : nullptr);
    } catch (const RanksError&) {
        if (root) throw;
        return kExitInputError;
    }
    return rc;
}

int refuseOnRanks(const std::string& command, std::ostream& err) {
    if (mpiRank() == 0)
        err << kErrorPrefix << "only `vantage viewshed` runs across MPI ranks (mpirun -np "
            << mpiSize() << "); run `vantage " << command << "` without mpirun\n";
    return kExitUsage;
}

}  // namespace vantage::cli
