#include <mpi.h>

#include <cstdlib>

#include "cpdip/reach/mpi.hpp"

namespace cpdip::mpi {
namespace {

int g_rank = 0, g_size = 1;
bool g_joined = false;

std::size_t ShareOf(std::size_t n, int r) {
  return n * static_cast<std::size_t>(r) / static_cast<std::size_t>(g_size);
}

}  // namespace

bool LaunchedByMpi() {
  for (const char* v : {"OMPI_COMM_WORLD_SIZE", "PMIX_RANK", "PMI_RANK", "PMI_SIZE"}) {
    if (std::getenv(v) != nullptr) return true;
  }
  return false;
}

void Init(int* argc, char*** argv) {
  if (g_joined || !LaunchedByMpi()) return;
  int initialized = 0;
  MPI_Initialized(&initialized);
  if (initialized == 0) {
    int provided = 0;
    // the ranks' simulation threads never call MPI; the thread that runs
    // an Executor does, one at a time (the Python module's is not its main one)
    MPI_Init_thread(argc, argv, MPI_THREAD_SERIALIZED, &provided);
  }
  MPI_Comm_rank(MPI_COMM_WORLD, &g_rank);
  MPI_Comm_size(MPI_COMM_WORLD, &g_size);
  g_joined = true;
}

void Finalize() {
  if (!g_joined) return;
  int finalized = 0;
  MPI_Finalized(&finalized);
  if (finalized == 0) MPI_Finalize();
  g_joined = false;
}

bool Active() { return g_joined; }
int Rank() { return g_rank; }
int Size() { return g_size; }

Executor::Executor(Criterion criterion, int threads, const std::atomic<bool>* stop,
                   std::function<void(std::size_t)> progress)
    : local_(criterion, threads, stop, std::move(progress)), stop_(stop) {}

std::size_t Executor::Share(std::size_t n) const {
  return ShareOf(n, g_rank + 1) - ShareOf(n, g_rank);
}

std::vector<Verdict> Executor::Run(const std::vector<SimulationConfig>& configs) {
  const std::size_t n = configs.size();
  const std::size_t lo = ShareOf(n, g_rank), hi = ShareOf(n, g_rank + 1);
  const std::vector<SimulationConfig> mine(configs.begin() + static_cast<long>(lo),
                                           configs.begin() + static_cast<long>(hi));
  const std::vector<Verdict> v = local_.Run(mine);
  std::vector<double> packed;  // three numbers a verdict
  for (const Verdict& x : v) {
    packed.insert(packed.end(), {x.ran ? 1.0 : 0.0, x.caught ? 1.0 : 0.0, x.fell_at_s});
  }
  std::vector<int> counts(static_cast<std::size_t>(g_size)), offsets(counts.size());
  for (int r = 0; r < g_size; ++r) {
    counts[static_cast<std::size_t>(r)] = static_cast<int>(3 * (ShareOf(n, r + 1) - ShareOf(n, r)));
    offsets[static_cast<std::size_t>(r)] = static_cast<int>(3 * ShareOf(n, r));
  }
  std::vector<double> all(3 * n);
  MPI_Allgatherv(packed.data(), static_cast<int>(packed.size()), MPI_DOUBLE, all.data(),
                 counts.data(), offsets.data(), MPI_DOUBLE, MPI_COMM_WORLD);
  // stopped anywhere: stopped everywhere, so that every rank ends together
  int here = (stop_ != nullptr && stop_->load()) ? 1 : 0, any = 0;
  MPI_Allreduce(&here, &any, 1, MPI_INT, MPI_LOR, MPI_COMM_WORLD);
  stopped_ = stopped_ || any != 0;
  std::vector<Verdict> out(n);
  for (std::size_t i = 0; i < n; ++i) {
    out[i].ran = all[3 * i] != 0.0;
    out[i].caught = all[3 * i + 1] != 0.0;
    out[i].fell_at_s = all[3 * i + 2];
  }
  return out;
}

}  // namespace cpdip::mpi
