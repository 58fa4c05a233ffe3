#pragma once
// Long work of roa, montecarlo, tune and batch: the MPI ranks it is split
// over (when the program was built with MPI and started by mpirun or srun),
// the progress bar on stderr, and Ctrl-C.

#include <atomic>
#include <chrono>
#include <cstddef>
#include <memory>
#include <mutex>
#include <string>

#include "cpdip/reach/reach.hpp"

namespace cpdip::cli {

/// Joins the MPI job when built with MPI and started by a launcher (mpirun,
/// srun: its environment says so); otherwise one process of one. Call first.
void InitCluster(int* argc, char*** argv);
/// Leaves the MPI job (if joined); call last.
void FinalizeCluster();
bool MpiBuilt();
int ClusterRank();  ///< 0 when not under MPI
int ClusterSize();  ///< 1 when not under MPI
/// Only rank 0 writes output (stdout, files, the progress bar, errors).
inline bool ClusterRoot() { return ClusterRank() == 0; }

/// Ctrl-C (SIGINT) and SIGTERM set the flag instead of ending the program,
/// so that the command can stop cleanly and print what it has.
void InstallStopHandler();
const std::atomic<bool>& StopFlag();
/// Exit status of a command stopped by Ctrl-C, after its partial output.
inline constexpr int kStoppedExit = 130;

/// A progress bar on stderr ("label: done/total runs, rate, time left"),
/// drawn only when stderr is a terminal and the output is not JSON, at most
/// ten times a second, from whichever thread reports.
class Progress {
 public:
  Progress(std::string label, bool json);
  ~Progress();
  void Expect(std::size_t runs);  ///< more runs to come
  void Done(std::size_t runs);    ///< runs finished (thread-safe)
  void Label(std::string label);
  void Finish();  ///< clears the bar

 private:
  void Draw(bool force);
  bool on_;
  std::string label_;
  std::atomic<std::size_t> total_{0}, done_{0};
  std::chrono::steady_clock::time_point start_, last_;
  std::mutex mutex_;
};

/// The executor of a command: the runs split over the MPI ranks (each on
/// `threads` threads, 0 all cores), or all here; stopped by StopFlag().
std::unique_ptr<Executor> MakeExecutor(const Criterion& criterion, int threads, Progress* progress);

}  // namespace cpdip::cli
