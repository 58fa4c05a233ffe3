#include "cpdip/io/mat_file.hpp"

#include <fmt/format.h>
#include <matio.h>

#include <algorithm>
#include <array>
#include <cctype>

#include "cpdip/core/error.hpp"

namespace cpdip::mat {

struct Writer::File {
  mat_t* mat = nullptr;
  bool failed = false;
};

namespace {

void CheckName(const std::string& name) {
  const bool ok = !name.empty() && name.size() <= 63 &&
                  std::isalpha(static_cast<unsigned char>(name[0])) != 0 &&
                  std::all_of(name.begin(), name.end(), [](char c) {
                    return std::isalnum(static_cast<unsigned char>(c)) != 0 || c == '_';
                  });
  if (!ok) throw InputError(fmt::format("internal error: '{}' is not a MATLAB name", name));
}

matvar_t* CharVar(const std::string& name, const std::string& text) {
  std::array<std::size_t, 2> dims = {1, text.size()};
  // matio copies nothing with MAT_F_DONT_COPY_DATA: the caller's text must
  // outlive the write, which it does (written at once)
  return Mat_VarCreate(name.c_str(), MAT_C_CHAR, MAT_T_UINT8, 2, dims.data(),
                       const_cast<char*>(text.data()), MAT_F_DONT_COPY_DATA);
}

}  // namespace

Writer::Writer(const std::filesystem::path& path) : file_(std::make_unique<File>()), path_(path) {
  file_->mat = Mat_CreateVer(path.string().c_str(), nullptr, MAT_FT_MAT5);
  if (file_->mat == nullptr) throw InputError(fmt::format("{}: cannot write", path.string()));
}

Writer::~Writer() {
  if (file_ && file_->mat != nullptr) Mat_Close(file_->mat);
}

void Writer::Matrix(const std::string& name, const Eigen::MatrixXd& m) {
  CheckName(name);
  std::array<std::size_t, 2> dims = {static_cast<std::size_t>(m.rows()),
                                     static_cast<std::size_t>(m.cols())};
  // Eigen's default storage is column-major, as MATLAB's
  Eigen::MatrixXd copy = m;
  matvar_t* v = Mat_VarCreate(name.c_str(), MAT_C_DOUBLE, MAT_T_DOUBLE, 2, dims.data(), copy.data(),
                              MAT_F_DONT_COPY_DATA);
  if (v == nullptr || Mat_VarWrite(file_->mat, v, MAT_COMPRESSION_NONE) != 0) file_->failed = true;
  if (v != nullptr) Mat_VarFree(v);
}

void Writer::Column(const std::string& name, std::span<const double> values) {
  Matrix(name, Eigen::Map<const Eigen::VectorXd>(values.data(),
                                                 static_cast<Eigen::Index>(values.size())));
}

void Writer::Text(const std::string& name, const std::string& text) {
  CheckName(name);
  matvar_t* v = CharVar(name, text);
  if (v == nullptr || Mat_VarWrite(file_->mat, v, MAT_COMPRESSION_NONE) != 0) file_->failed = true;
  if (v != nullptr) Mat_VarFree(v);
}

void Writer::TextColumn(const std::string& name, const std::vector<std::string>& items) {
  CheckName(name);
  std::array<std::size_t, 2> dims = {items.size(), 1};
  matvar_t* cell = Mat_VarCreate(name.c_str(), MAT_C_CELL, MAT_T_CELL, 2, dims.data(), nullptr, 0);
  if (cell == nullptr) {
    file_->failed = true;
    return;
  }
  // each element owns a copy of its text (the cell frees its elements)
  for (std::size_t i = 0; i < items.size(); ++i) {
    std::array<std::size_t, 2> d = {1, items[i].size()};
    matvar_t* e = Mat_VarCreate(nullptr, MAT_C_CHAR, MAT_T_UINT8, 2, d.data(),
                                const_cast<char*>(items[i].data()), 0);
    if (e == nullptr) {
      file_->failed = true;
      break;
    }
    Mat_VarSetCell(cell, static_cast<int>(i), e);
  }
  if (Mat_VarWrite(file_->mat, cell, MAT_COMPRESSION_NONE) != 0) file_->failed = true;
  Mat_VarFree(cell);
}

void Writer::Close() {
  if (file_->mat != nullptr) {
    if (Mat_Close(file_->mat) != 0) file_->failed = true;
    file_->mat = nullptr;
  }
  if (file_->failed) throw InputError(fmt::format("{}: cannot write", path_.string()));
}

namespace {

constexpr std::array<const char*, 17> kTrajectoryColumns = {
    "t",       "x",       "th1",    "th2",      "xd",       "th1d",
    "th2d",    "u",       "x_meas", "th1_meas", "th2_meas", "x_est",
    "th1_est", "th2_est", "xd_est", "th1d_est", "th2d_est"};

}  // namespace

void WriteTrajectoryMat(const std::filesystem::path& path, std::span<const Sample> samples) {
  const auto n = static_cast<Eigen::Index>(samples.size());
  Eigen::MatrixXd table(n, 17);
  for (Eigen::Index k = 0; k < n; ++k) {
    const Sample& s = samples[static_cast<std::size_t>(k)];
    table(k, 0) = s.t;
    table.block<1, 6>(k, 1) = s.x.transpose();
    table(k, 7) = s.u;
    table.block<1, 3>(k, 8) = s.measured.transpose();
    table.block<1, 6>(k, 11) = s.estimated.transpose();
  }
  Writer w(path);
  for (Eigen::Index c = 0; c < 17; ++c) w.Matrix(kTrajectoryColumns[c], table.col(c));
  w.Matrix("state", table.middleCols(1, 6));
  w.Matrix("measured", table.middleCols(8, 3));
  w.Matrix("estimate", table.middleCols(11, 6));
  w.TextColumn("columns", {kTrajectoryColumns.begin(), kTrajectoryColumns.end()});
  w.Close();
}

void WriteLogMat(const std::filesystem::path& path, const runlog::Scan& scan) {
  const runlog::CycleTable table = runlog::Tabulate(scan);
  Writer w(path);
  for (std::size_t i = 0; i < table.names.size(); ++i) w.Column(table.names[i], table.columns[i]);
  w.TextColumn("supervisor", table.supervisor);
  w.TextColumn("trip", table.trip);
  std::vector<std::string> names = table.names;
  names.push_back("supervisor");
  names.push_back("trip");
  w.TextColumn("columns", names);
  // the events and parameter changes beside (FormatEventsCsv's columns)
  const runlog::EventTable e = runlog::TabulateEvents(scan);
  w.Column("event_t", e.t);
  w.Column("event_cycle", e.cycle);
  w.Column("event_request", e.request);
  w.Column("event_value", e.value);
  w.Column("event_limit", e.limit);
  for (int i = 0; i < 6; ++i) {
    std::vector<double> o(e.t.size()), n(e.t.size());
    for (std::size_t r = 0; r < e.t.size(); ++r) {
      o[r] = e.old_value[r][static_cast<std::size_t>(i)];
      n[r] = e.new_value[r][static_cast<std::size_t>(i)];
    }
    w.Column(fmt::format("event_old_{}", i + 1), o);
    w.Column(fmt::format("event_new_{}", i + 1), n);
  }
  w.TextColumn("event_kind", e.kind);
  w.TextColumn("event_detail", e.detail);
  w.TextColumn("event_source", e.source);
  w.TextColumn("event_verdict", e.verdict);
  w.TextColumn("event_reason", e.reason);
  w.Close();
}

}  // namespace cpdip::mat
