#pragma once
// Helpers shared by the subcommands of the `cpdip` program: list parsing,
// rig loading, JSON output that never carries NaN, matrix tables.

#include <nlohmann/json.hpp>

#include <Eigen/Core>
#include <complex>
#include <string>
#include <string_view>
#include <vector>

#include "cpdip/model/rig.hpp"

namespace cpdip::cli {

/// Parses "a,b,c" into exactly `count` finite numbers (count 0: any number
/// of them); throws InputError naming `option` and the bad item.
std::vector<double> ParseNumberList(std::string_view option, std::string_view text,
                                    std::size_t count, bool allow_inf = false);

/// The rig of `--params FILE`, or the built-in default when `path` is empty.
Rig LoadRigOption(const std::string& path);

/// Writes `doc` to stdout, indented; throws NumericalError if any number in
/// it is not finite (stdout never carries NaN or inf).
void EmitJson(const nlohmann::json& doc);

nlohmann::json ToJson(const Eigen::MatrixXd& m);      ///< rows of numbers
nlohmann::json VectorJson(const Eigen::VectorXd& v);  ///< a flat list
nlohmann::json EigenvaluesJson(const std::vector<std::complex<double>>& eig);

/// Eigenvalues of a square matrix, sorted by real part (largest first), then
/// by imaginary part (largest first).
std::vector<std::complex<double>> SortedEigenvalues(const Eigen::MatrixXd& a);

/// A matrix as aligned text rows, each prefixed by `indent`.
std::string MatrixText(const Eigen::MatrixXd& m, std::string_view indent = "  ");
/// "-1.234 + 5.678i" style text for an eigenvalue.
std::string ComplexText(std::complex<double> z);

}  // namespace cpdip::cli
