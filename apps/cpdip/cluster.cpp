#include "cluster.hpp"

#include "cpdip/core/error.hpp"

#include <fmt/format.h>
#include <unistd.h>

#include <csignal>
#include <cstdlib>
#include <iostream>
#include <vector>

#ifdef CPDIP_HAVE_MPI
#include "cpdip/reach/mpi.hpp"
#endif

namespace cpdip::cli {

namespace {

std::atomic<bool> g_stop{false};
int g_rank = 0, g_size = 1;
bool g_mpi = false;

#ifndef CPDIP_HAVE_MPI
// (without MPI: to warn that each process runs everything) the environment
// a launcher gives its processes (Open MPI's mpirun, PMIx, Slurm's srun with
// PMI or PMIx)
bool LaunchedByMpi() {
  for (const char* v : {"OMPI_COMM_WORLD_SIZE", "PMIX_RANK", "PMI_RANK", "PMI_SIZE"}) {
    if (std::getenv(v) != nullptr) return true;
  }
  return false;
}
#endif

extern "C" void OnLongWorkStop(int) { g_stop.store(true); }

}  // namespace

void InitCluster(int* argc, char*** argv) {
#ifdef CPDIP_HAVE_MPI
  mpi::Init(argc, argv);
  if (mpi::Active()) {
    g_rank = mpi::Rank();
    g_size = mpi::Size();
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
  if (g_mpi) mpi::Finalize();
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
  if (g_mpi) {
    // the ranks split each batch (reach/mpi.hpp); the bar counts this rank's share
    struct Split final : Executor {
      Split(Criterion c, int t, Progress* p)
          : mpi(c, t, &g_stop,
                p ? std::function<void(std::size_t)>([p](std::size_t n) { p->Done(n); })
                  : std::function<void(std::size_t)>()),
            progress(p) {}
      std::vector<Verdict> Run(const std::vector<SimulationConfig>& configs) override {
        if (progress) progress->Expect(mpi.Share(configs.size()));
        return mpi.Run(configs);
      }
      bool stopped() const override { return mpi.stopped(); }
      mpi::Executor mpi;
      Progress* progress;
    };
    return std::make_unique<Split>(criterion, threads, progress);
  }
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
