#pragma once
// The JSON and text helpers of the documents both fronts emit (the `cpdip`
// program and the Python module): matrices as rows, states by coordinate,
// eigenvalues as {"re", "im"}, and the check that no number is NaN or inf.

#include <nlohmann/json.hpp>

#include <Eigen/Core>
#include <complex>
#include <string>
#include <string_view>
#include <vector>

namespace cpdip::docs {

/// Throws NumericalError naming the path (`where` and below) of the first
/// number in `j` that is not finite.
void CheckFinite(const nlohmann::json& j, const std::string& where);

nlohmann::json ToJson(const Eigen::MatrixXd& m);  ///< rows of numbers
/// {"x_m", "th1_rad", "th2_rad", "xd_m_s", "th1d_rad_s", "th2d_rad_s"}: a
/// state-sized quantity (a tracking error) by coordinate, in SI
nlohmann::json StateJson(const Eigen::Matrix<double, 6, 1>& v);
nlohmann::json VectorJson(const Eigen::VectorXd& v);  ///< a flat list
nlohmann::json EigenvaluesJson(const std::vector<std::complex<double>>& eig);

// (SortedEigenvalues, for the tables and JSON: numerics/spectral.hpp)

/// A matrix as aligned text rows, each prefixed by `indent`.
std::string MatrixText(const Eigen::MatrixXd& m, std::string_view indent = "  ");
/// "-1.234 + 5.678i" style text for an eigenvalue.
std::string ComplexText(std::complex<double> z);

}  // namespace cpdip::docs
