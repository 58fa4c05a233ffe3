#include "cpdip/docs/format.hpp"

#include <fmt/format.h>

#include <cmath>

#include "cpdip/core/error.hpp"

namespace cpdip::docs {

nlohmann::json StateJson(const Eigen::Matrix<double, 6, 1>& v) {
  return {{"x_m", v[0]},    {"th1_rad", v[1]},    {"th2_rad", v[2]},
          {"xd_m_s", v[3]}, {"th1d_rad_s", v[4]}, {"th2d_rad_s", v[5]}};
}

void CheckFinite(const nlohmann::json& j, const std::string& where) {
  if (j.is_number_float() && !std::isfinite(j.get<double>())) {
    throw NumericalError(
        fmt::format("internal error: non-finite number at {} in the output", where));
  }
  if (j.is_array()) {
    // the path of an element only when it is needed: long series stay cheap
    for (std::size_t i = 0; i < j.size(); ++i) {
      const nlohmann::json& e = j[i];
      if (e.is_number_float() && std::isfinite(e.get<double>())) continue;
      if (e.is_number_float() || e.is_structured()) CheckFinite(e, fmt::format("{}[{}]", where, i));
    }
  } else if (j.is_object()) {
    for (const auto& [k, v] : j.items()) CheckFinite(v, where + "." + k);
  }
}

nlohmann::json ToJson(const Eigen::MatrixXd& m) {
  nlohmann::json rows = nlohmann::json::array();
  for (Eigen::Index i = 0; i < m.rows(); ++i) {
    nlohmann::json row = nlohmann::json::array();
    for (Eigen::Index j = 0; j < m.cols(); ++j) row.push_back(m(i, j));
    rows.push_back(row);
  }
  return rows;
}

nlohmann::json VectorJson(const Eigen::VectorXd& v) {
  nlohmann::json out = nlohmann::json::array();
  for (Eigen::Index i = 0; i < v.size(); ++i) out.push_back(v[i]);
  return out;
}

nlohmann::json EigenvaluesJson(const std::vector<std::complex<double>>& eig) {
  nlohmann::json out = nlohmann::json::array();
  for (const auto& z : eig) out.push_back({{"re", z.real()}, {"im", z.imag()}});
  return out;
}

std::string MatrixText(const Eigen::MatrixXd& m, std::string_view indent) {
  std::string out;
  for (Eigen::Index i = 0; i < m.rows(); ++i) {
    out += indent;
    for (Eigen::Index j = 0; j < m.cols(); ++j) out += fmt::format("{:>13.6g}", m(i, j));
    out += '\n';
  }
  return out;
}

std::string ComplexText(std::complex<double> z) {
  if (z.imag() == 0.0) return fmt::format("{:.6g}", z.real());
  return fmt::format("{:.6g} {} {:.6g}i", z.real(), z.imag() < 0 ? '-' : '+', std::abs(z.imag()));
}

}  // namespace cpdip::docs
