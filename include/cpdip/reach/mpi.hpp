#pragma once
/// @file
/// roa, montecarlo and tune over MPI ranks (docs/cluster.md): the runs an
/// Executor is given split over the ranks of MPI_COMM_WORLD, every rank
/// getting every verdict, so that all take the same next step and give the
/// same answer as one process. Library `cpdip_mpi`, built when Open MPI is
/// found; the program and the Python module both use it.

#include <atomic>
#include <functional>
#include <memory>

#include "cpdip/reach/reach.hpp"

namespace cpdip::mpi {

/// Whether a launcher started this process (Open MPI's mpirun, PMIx, Slurm's
/// srun with PMI or PMIx): the environment says so.
bool LaunchedByMpi();

/// Joins the MPI job when launched by one (MPI_THREAD_SERIALIZED: one thread
/// at a time calls MPI, not always the same one); a no-op otherwise or when
/// already joined. Finalize leaves it (a no-op when not joined).
void Init(int* argc, char*** argv);
void Finalize();
bool Active();  ///< joined a job
int Rank();     ///< 0 when not under MPI
int Size();     ///< 1 when not under MPI

/// Rank r runs [n r / size, n (r + 1) / size) of each batch on `threads`
/// threads (LocalExecutor), then every rank gathers every verdict; stopped
/// anywhere (`stop` on any rank) is stopped everywhere. `progress` counts
/// this rank's runs.
class Executor final : public cpdip::Executor {
 public:
  Executor(Criterion criterion, int threads, const std::atomic<bool>* stop,
           std::function<void(std::size_t)> progress = {});
  std::vector<Verdict> Run(const std::vector<SimulationConfig>& configs) override;
  bool stopped() const override { return stopped_; }
  /// the share of `n` runs this rank runs (for a progress bar's total)
  std::size_t Share(std::size_t n) const;

 private:
  LocalExecutor local_;
  const std::atomic<bool>* stop_;
  bool stopped_ = false;
};

}  // namespace cpdip::mpi
