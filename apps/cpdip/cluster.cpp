#include "cluster.hpp"

#include "cpdip/core/error.hpp"

#include <fmt/format.h>
#include <unistd.h>

#include <csignal>
#include <cstdlib>
#include <iostream>
#include <vector>

#ifdef CPDIP_HAVE_MPI
#include <mpi.h>
#endif

namespace cpdip::cli {

namespace {

std::atomic<bool> g_stop{false};
int g_rank = 0, g_size = 1;
bool g_mpi = false;

extern "C" void OnLongWorkStop(int) { g_stop.store(true); }

// the environment a launcher gives its processes (Open MPI's mpirun, PMIx,
// Slurm's srun with PMI or PMIx)
bool LaunchedByMpi() {
  for (const char* v : {"OMPI_COMM_WORLD_SIZE", "PMIX_RANK", "PMI_RANK", "PMI_SIZE"}) {
    if (std::getenv(v) != nullptr) return true;
  }
  return false;
}

#ifdef CPDIP_HAVE_MPI
// the runs split over the ranks: rank r takes [n r / size, n (r + 1) / size),
// runs it here, and every rank gets every verdict, so that all of them take
// the same next step
class MpiExecutor final : public Executor {
 public:
  MpiExecutor(Criterion criterion, int threads, Progress* progress)
      : local_(criterion, threads, &g_stop,
               progress ? std::function<void(std::size_t)>(
                              [progress](std::size_t n) { progress->Done(n); })
                        : std::function<void(std::size_t)>()),
        progress_(progress) {}

  std::vector<Verdict> Run(const std::vector<SimulationConfig>& configs) override {
    const auto share = [&](int r) {
      return configs.size() * static_cast<std::size_t>(r) / static_cast<std::size_t>(g_size);
    };
    const std::size_t lo = share(g_rank), hi = share(g_rank + 1);
    if (progress_) progress_->Expect(hi - lo);
    const std::vector<SimulationConfig> mine(configs.begin() + static_cast<long>(lo),
                                             configs.begin() + static_cast<long>(hi));
    const std::vector<Verdict> v = local_.Run(mine);
    std::vector<double> packed;  // three numbers a verdict
    for (const Verdict& x : v) {
      packed.insert(packed.end(), {x.ran ? 1.0 : 0.0, x.caught ? 1.0 : 0.0, x.fell_at_s});
    }
    std::vector<int> counts(static_cast<std::size_t>(g_size)), offsets(counts.size());
    for (int r = 0; r < g_size; ++r) {
      counts[static_cast<std::size_t>(r)] = static_cast<int>(3 * (share(r + 1) - share(r)));
      offsets[static_cast<std::size_t>(r)] = static_cast<int>(3 * share(r));
    }
    std::vector<double> all(3 * configs.size());
    MPI_Allgatherv(packed.data(), static_cast<int>(packed.size()), MPI_DOUBLE, all.data(),
                   counts.data(), offsets.data(), MPI_DOUBLE, MPI_COMM_WORLD);
    // stopped anywhere: stopped everywhere, so that every rank ends together
    int here = g_stop.load() ? 1 : 0, any = 0;
    MPI_Allreduce(&here, &any, 1, MPI_INT, MPI_LOR, MPI_COMM_WORLD);
    stopped_ = stopped_ || any != 0;
    std::vector<Verdict> out(configs.size());
    for (std::size_t i = 0; i < out.size(); ++i) {
      out[i].ran = all[3 * i] != 0.0;
      out[i].caught = all[3 * i + 1] != 0.0;
      out[i].fell_at_s = all[3 * i + 2];
    }
    return out;
  }
  bool stopped() const override { return stopped_; }

 private:
  LocalExecutor local_;
  Progress* progress_;
  bool stopped_ = false;
};
#endif

}  // namespace

void InitCluster(int* argc, char*** argv) {
#ifdef CPDIP_HAVE_MPI
  if (LaunchedByMpi()) {
    int provided = 0;
    // the threads of each rank never call MPI: the main thread does
    MPI_Init_thread(argc, argv, MPI_THREAD_FUNNELED, &provided);
    MPI_Comm_rank(MPI_COMM_WORLD, &g_rank);
    MPI_Comm_size(MPI_COMM_WORLD, &g_size);
    g_mpi = true;
  }
#else
  (void)argc;
  (void)argv;
  if (LaunchedByMpi() && std::getenv("CPDIP_QUIET_MPI") == nullptr) {
    // every process would do all the work and print it: say so once each
    std::cerr << "cpdip: warning: started by an MPI launcher, but this cpdip was built without "
                 "MPI; each process runs everything alone\n";
  }
#endif
}

void FinalizeCluster() {
#ifdef CPDIP_HAVE_MPI
  if (g_mpi) MPI_Finalize();
  g_mpi = false;
#endif
}

bool MpiBuilt() {
#ifdef CPDIP_HAVE_MPI
  return true;
#else
  return false;
#endif
}

int ClusterRank() { return g_rank; }
int ClusterSize() { return g_size; }

void InstallStopHandler() {
  std::signal(SIGINT, OnLongWorkStop);
  std::signal(SIGTERM, OnLongWorkStop);
}

const std::atomic<bool>& StopFlag() { return g_stop; }

Progress::Progress(std::string label, bool json)
    : on_(!json && ClusterRoot() && ::isatty(STDERR_FILENO) == 1),
      label_(std::move(label)),
      start_(std::chrono::steady_clock::now()),
      last_(start_ - std::chrono::seconds(1)) {}  // the first report draws at once

Progress::~Progress() { Finish(); }

void Progress::Expect(std::size_t runs) { total_ += runs; }

void Progress::Label(std::string label) {
  const std::lock_guard<std::mutex> lock(mutex_);
  label_ = std::move(label);
}

void Progress::Done(std::size_t runs) {
  done_ += runs;
  Draw(false);
}

void Progress::Draw(bool force) {
  if (!on_) return;
  const std::unique_lock<std::mutex> lock(mutex_, std::try_to_lock);
  if (!lock.owns_lock()) return;
  const auto now = std::chrono::steady_clock::now();
  if (!force && now - last_ < std::chrono::milliseconds(100)) return;
  last_ = now;
  const std::size_t done = done_, total = std::max(total_.load(), done);
  const double elapsed = std::chrono::duration<double>(now - start_).count();
  const double rate = elapsed > 0 ? static_cast<double>(done) / elapsed : 0.0;
  const double left = rate > 0 ? static_cast<double>(total - done) / rate : 0.0;
  constexpr int kWidth = 24;
  const int filled = total > 0 ? static_cast<int>(kWidth * done / total) : 0;
  std::cerr << fmt::format("\r{}: [{}{}] {}/{} runs, {:.0f} runs/s, {:.0f} s left\x1b[K", label_,
                           std::string(static_cast<std::size_t>(filled), '#'),
                           std::string(static_cast<std::size_t>(kWidth - filled), '.'), done, total,
                           rate, left)
            << std::flush;
}

void Progress::Finish() {
  if (!on_) return;
  const std::lock_guard<std::mutex> lock(mutex_);
  std::cerr << "\r\x1b[K" << std::flush;
  on_ = false;
}

std::unique_ptr<Executor> MakeExecutor(const Criterion& criterion, int threads,
                                       Progress* progress) {
  if (threads < 0 || threads > 1024) {
    throw InputError(fmt::format("--threads {}: expected 0 (all cores) to 1024", threads));
  }
#ifdef CPDIP_HAVE_MPI
  if (g_mpi) return std::make_unique<MpiExecutor>(criterion, threads, progress);
#endif
  // one process: the progress bar counts what the batch finishes
  struct Counted final : Executor {
    Counted(Criterion c, int t, Progress* p)
        : local(c, t, &g_stop,
                p ? std::function<void(std::size_t)>([p](std::size_t n) { p->Done(n); })
                  : std::function<void(std::size_t)>()),
          progress(p) {}
    std::vector<Verdict> Run(const std::vector<SimulationConfig>& configs) override {
      if (progress) progress->Expect(configs.size());
      return local.Run(configs);
    }
    bool stopped() const override { return local.stopped(); }
    LocalExecutor local;
    Progress* progress;
  };
  return std::make_unique<Counted>(criterion, threads, progress);
}

}  // namespace cpdip::cli
