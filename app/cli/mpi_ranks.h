// Past one machine: the `vantage` binary as one rank of an MPI job (Open MPI; docs/scale.md).
//
//   mpirun -np N vantage viewshed DEM --observers FILE --out counts.tif
//
// splits the observers across the N ranks in contiguous blocks; each rank computes the
// cumulative counts of its block (engine/terrain.h cumulativeViewshed), the counts are summed to
// rank 0 (MPI_Reduce on uint32), and rank 0 alone writes the output and the stats. Sums of
// integers: the output is the single process's bit for bit.
//
// MPI stays out of the engine (a pure library): it lives here and in mpi_ranks.cpp, which is
// compiled against MPI when CMake's VANTAGE_MPI is on (VANTAGE_HAVE_MPI) and as a no-MPI fallback
// (one rank, every collective a no-op) when it is off. Started without mpirun the binary is a
// plain single process: MPI_Init is called only when a launcher's environment is present
// (OMPI_COMM_WORLD_SIZE, PMI_SIZE or PMIX_RANK), so tests and scripts that run `vantage` directly
// never touch MPI.
//
// Errors never hang the job: every collective below is preceded by an agreement
// (ranksAgree) in which each rank says whether it failed; a failing rank takes part in exactly one
// agreement (the one the others are waiting in), and then every rank throws the same RanksError
// (the message of the lowest failing rank), so all of them exit non-zero and rank 0 alone prints
// it. Nothing is written by a rank that is not rank 0.
#pragma once

#include "engine/error.h"

#include <cstddef>
#include <cstdint>
#include <iosfwd>
#include <string>
#include <vector>

namespace vantage::cli {

// True when the process was started by an MPI launcher (mpirun / srun: OMPI_COMM_WORLD_SIZE,
// PMI_SIZE or PMIX_RANK in the environment).
bool launchedByMpiLauncher();
// True when this binary was built with MPI (VANTAGE_MPI).
bool mpiBuiltIn();

// The process's MPI session, held by main(): MPI_Init_thread (funneled: only the main thread
// calls MPI; the engine's workers do not) when built with MPI and launched by a launcher,
// MPI_Finalize on destruction. Otherwise nothing.
class MpiSession {
public:
    MpiSession(int& argc, char**& argv);
    ~MpiSession();
    MpiSession(const MpiSession&) = delete;
    MpiSession& operator=(const MpiSession&) = delete;
};

// This process's rank and the number of ranks (0 and 1 without MPI or without a launcher).
int mpiRank();
int mpiSize();
// Ranks on this node (OMPI_COMM_WORLD_LOCAL_SIZE; 1 without a launcher): --threads 0 shares the
// node's hardware threads among them.
int mpiLocalSize();

// An error every rank agreed on (thrown on each rank by ranksAgree).
struct RanksError : InputError {
    RanksError(const std::string& message, int failedRank) : InputError(message), rank(failedRank) {}
    int rank;  // the lowest rank that failed
};

// Collective: every rank passes its own failure (nullptr: none). Returns when no rank failed;
// else throws RanksError on every rank with the message of the lowest failing rank (prefixed
// "rank R: " when R is not 0). Waits by polling (a sleeping rank leaves its core to the ranks
// still computing). No-op with one rank (a failure then is the caller's own exception).
void ranksAgree(const std::string* failure);

// Contiguous block of `count` items for `rank` of `size`: the first count % size ranks get one
// more than the others. blockSizes: every rank's block size, in rank order.
struct RankBlock {
    std::size_t begin = 0, end = 0;
};
RankBlock rankBlock(std::size_t count, int rank, int size);
std::vector<int> rankBlockSizes(std::size_t count, int size);

// Collective (after ranksAgree(nullptr)): sums `counts` element-wise onto rank 0 (MPI_Reduce,
// MPI_UINT32_T, MPI_SUM); other ranks' vectors are left as they were. No-op with one rank.
void ranksSumToRoot(std::vector<std::uint32_t>& counts);
// A rectangle of a raster: rows [row0, row0 + rows), columns [col0, col0 + cols).
struct RankRect {
    int row0 = 0, rows = 0, col0 = 0, cols = 0;
    std::size_t cells() const { return std::size_t(rows) * std::size_t(cols); }
};
// Collective (after ranksAgree(nullptr)): every rank r > 0 sends `mine`, the bytes of its
// rectangle rects[r] (row-major, rows x cols), and rank 0 receives each straight into its place
// in `full` (a raster `nx` bytes wide; an MPI vector type, no staging copy). rects: every rank's,
// the same on all ranks; rank 0's own is not sent. No-op with one rank.
void ranksGatherRectsToRoot(const std::vector<RankRect>& rects, const std::vector<std::uint8_t>& mine,
                            std::vector<std::uint8_t>& full, int nx);
// Collective: every rank's `value` on rank 0, in rank order (other ranks: an empty vector). One
// rank: {value}.
std::vector<double> ranksGatherToRoot(double value);

// `vantage viewshed` across the ranks (main's dispatch): with one rank, runViewshed itself. With
// several, runViewshed on every rank (its stdout text on rank 0 only, --threads 0 sharing the
// node among its ranks), any exception agreed on (ranksAgree) so that every rank exits non-zero;
// rank 0 rethrows the agreed error for main to print, the others return kExitInputError quietly.
// --observers / --trajectory split the observers; a single observer splits its quadrants
// (app/cli/mpi_quadrants.h).
struct ViewshedCommandOptions;
int runViewshedOnRanks(const ViewshedCommandOptions& opts, std::ostream& out, std::ostream& err);

// main(): with several ranks, the commands other than viewshed are refused (each rank would do
// all of the work and write the same files): prints the error on rank 0, returns kExitUsage.
int refuseOnRanks(const std::string& command, std::ostream& err);

}  // namespace vantage::cli
