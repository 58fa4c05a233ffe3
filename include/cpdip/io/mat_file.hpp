#pragma once
/// @file
/// MATLAB's .mat files (level 5, what MATLAB's and Octave's `load` read), by
/// matio (Debian's libmatio-dev): a run's trajectory, a runtime log's cycles
/// and an LQR design, beside their CSV and JSON (docs/matlab.md).

#include <Eigen/Core>
#include <filesystem>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "cpdip/loop/recorder.hpp"
#include "cpdip/runtime/log.hpp"

namespace cpdip::mat {

/// A .mat file being written: each call adds a variable; Close (or the
/// destructor) finishes it. Names are MATLAB identifiers (letters, digits,
/// underscores, a letter first); InputError naming the file if it cannot be
/// written.
class Writer {
 public:
  explicit Writer(const std::filesystem::path& path);
  ~Writer();
  Writer(const Writer&) = delete;
  Writer& operator=(const Writer&) = delete;

  /// A real matrix (double), rows x cols as given.
  void Matrix(const std::string& name, const Eigen::MatrixXd& m);
  /// A column vector (N x 1) of doubles.
  void Column(const std::string& name, std::span<const double> values);
  /// A char row vector.
  void Text(const std::string& name, const std::string& text);
  /// A cell array (N x 1) of char row vectors, MATLAB's cellstr.
  void TextColumn(const std::string& name, const std::vector<std::string>& items);
  /// Finishes the file; InputError if it could not be written.
  void Close();

 private:
  struct File;
  std::unique_ptr<File> file_;
  std::filesystem::path path_;
};

/// trajectory.csv's columns as variables of the same names (t, x, th1, th2,
/// xd, th1d, th2d, u, x_meas, ..., th2d_est), each N x 1, and the same as
/// matrices: `state` (N x 6), `measured` (N x 3), `estimate` (N x 6), with
/// `columns` (the names, a cellstr). t is exact (the CSV prints 6 decimals).
void WriteTrajectoryMat(const std::filesystem::path& path, std::span<const Sample> samples);

/// A runtime log's cycle records (cpdip log export --mat): the numeric
/// columns of the log's CSV by name, each N x 1 (the true state only when
/// every record has it: a rig's log has none), `supervisor` and `trip` as
/// cellstrs, and `columns`.
void WriteLogMat(const std::filesystem::path& path, const runlog::Scan& scan);

}  // namespace cpdip::mat
