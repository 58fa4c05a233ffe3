#include "cli_util.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <iostream>

#include "cpdip/core/error.hpp"
#include "cpdip/io/rig_file.hpp"

namespace cpdip::cli {

std::vector<double> ParseNumberList(std::string_view option, std::string_view text,
                                    std::size_t count, bool allow_inf) {
  std::vector<double> values;
  std::size_t start = 0;
  while (start <= text.size()) {
    const std::size_t comma = std::min(text.find(',', start), text.size());
    std::string_view item = text.substr(start, comma - start);
    while (!item.empty() && item.front() == ' ') item.remove_prefix(1);
    while (!item.empty() && item.back() == ' ') item.remove_suffix(1);
    if (!item.empty() && item.front() == '+') item.remove_prefix(1);
    double v = 0.0;
    const auto [end, ec] = std::from_chars(item.data(), item.data() + item.size(), v);
    if (item.empty() || ec != std::errc() || end != item.data() + item.size()) {
      throw InputError(fmt::format("{}: item {} \"{}\" is not a number (in \"{}\")", option,
                                   values.size() + 1, item, text));
    }
    if (std::isnan(v) || (std::isinf(v) && !(allow_inf && v > 0))) {
      throw InputError(fmt::format("{}: item {} = {}: expected a finite number{}", option,
                                   values.size() + 1, item, allow_inf ? " or inf" : ""));
    }
    values.push_back(v);
    start = comma + 1;
  }
  if (count != 0 && values.size() != count) {
    throw InputError(fmt::format("{}: expected {} comma-separated numbers, got {} (\"{}\")", option,
                                 count, values.size(), text));
  }
  return values;
}

Rig LoadRigOption(const std::string& path) {
  return path.empty() ? DefaultRig() : LoadRigFile(path);
}

void SetRigOption(Scenario& scenario, const std::string& path) {
  ReplaceRig(scenario, LoadRigOption(path));
}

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

void EmitJson(const nlohmann::json& doc) {
  CheckFinite(doc, "$");
  std::cout << doc.dump(2) << '\n';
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

}  // namespace cpdip::cli
