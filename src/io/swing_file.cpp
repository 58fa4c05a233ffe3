#include "cpdip/io/swing_file.hpp"

#include <fmt/format.h>

#include <charconv>
#include <cmath>
#include <fstream>
#include <numbers>
#include <optional>
#include <vector>

#include "cpdip/core/error.hpp"
#include "cpdip/core/units.hpp"
#include "toml_input.hpp"

namespace cpdip {
namespace {

std::string_view Trim(std::string_view s) {
  const auto first = s.find_first_not_of(" \t\r");
  if (first == std::string_view::npos) return {};
  const auto last = s.find_last_not_of(" \t\r");
  return s.substr(first, last - first + 1);
}

std::vector<std::string_view> SplitFields(std::string_view line) {
  std::vector<std::string_view> out;
  for (;;) {
    const auto comma = line.find(',');
    out.push_back(Trim(line.substr(0, comma)));
    if (comma == std::string_view::npos) return out;
    line.remove_prefix(comma + 1);
  }
}

// the field as a finite double, or an InputError at SOURCE:LINE naming the column
double Number(std::string_view field, std::string_view source, std::size_t line,
              std::string_view column) {
  if (field.size() > 1 && field.front() == '+') field.remove_prefix(1);  // from_chars takes no '+'
  double v = 0.0;
  const char* end = field.data() + field.size();
  const auto [ptr, ec] = std::from_chars(field.data(), end, v);
  if (field.empty() || ec == std::errc::invalid_argument || ptr != end) {
    throw InputError(
        fmt::format("{}:{}: column '{}': \"{}\" is not a number", source, line, column, field));
  }
  if (ec == std::errc::result_out_of_range || !std::isfinite(v)) {
    throw InputError(
        fmt::format("{}:{}: column '{}': {} is not a finite number", source, line, column, field));
  }
  return v;
}

}  // namespace

AngleUnit ParseAngleUnit(std::string_view text, std::string_view what) {
  if (text == "rad") return AngleUnit::kRad;
  if (text == "deg") return AngleUnit::kDeg;
  if (text == "counts") return AngleUnit::kCounts;
  throw InputError(
      fmt::format("{} \"{}\": expected one of \"rad\", \"deg\", \"counts\"", what, text));
}

std::string_view AngleUnitName(AngleUnit unit) {
  switch (unit) {
    case AngleUnit::kRad:
      return "rad";
    case AngleUnit::kDeg:
      return "deg";
    case AngleUnit::kCounts:
      return "counts";
  }
  return "rad";
}

double AngleToRadians(AngleUnit unit, std::int64_t counts_per_rev) {
  switch (unit) {
    case AngleUnit::kRad:
      return 1.0;
    case AngleUnit::kDeg:
      return kRadPerDeg;
    case AngleUnit::kCounts:
      break;
  }
  if (counts_per_rev <= 0) {
    throw InputError(fmt::format(
        "angles in encoder counts need the counts per revolution (> 0), got {}", counts_per_rev));
  }
  return 2.0 * std::numbers::pi / static_cast<double>(counts_per_rev);
}

SwingRecord ParseSwingCsv(std::string_view text, std::string_view source,
                          const SwingCsvOptions& o) {
  if (o.unit == AngleUnit::kCounts && o.counts_per_rev <= 0) {
    throw InputError(
        fmt::format("{}: theta in encoder counts needs the counts per revolution (> 0), got {}",
                    source, o.counts_per_rev));
  }
  if (!std::isfinite(o.offset_rad) || !(o.max_step_deviation > 0.0) ||
      !(o.max_step_deviation < 1.0)) {
    throw InputError(
        fmt::format("{}: angle offset {} rad must be finite and the step tolerance {} in (0, 1)",
                    source, o.offset_rad, o.max_step_deviation));
  }
  const double to_rad = AngleToRadians(o.unit, o.counts_per_rev);
  std::optional<std::size_t> t_col, th_col;
  std::size_t needed = 0, header_line = 0;
  std::vector<double> t, th;
  std::vector<std::size_t> lines;  // the file line of each sample, for messages
  std::size_t line_no = 0;
  if (text.starts_with("\xEF\xBB\xBF")) text.remove_prefix(3);  // a UTF-8 byte-order mark
  while (!text.empty()) {
    const auto nl = text.find('\n');
    const std::string_view line = Trim(text.substr(0, nl));
    text.remove_prefix(nl == std::string_view::npos ? text.size() : nl + 1);
    ++line_no;
    if (line.empty() || line.front() == '#') continue;
    const std::vector<std::string_view> fields = SplitFields(line);
    if (header_line == 0) {
      header_line = line_no;
      for (std::size_t i = 0; i < fields.size(); ++i) {
        std::string_view name = fields[i];
        if (name.size() >= 2 && name.front() == '"' && name.back() == '"') {
          name = name.substr(1, name.size() - 2);
        }
        if (name == "t" && !t_col) t_col = i;
        if (name == "theta" && !th_col) th_col = i;
      }
      if (!t_col || !th_col) {
        throw InputError(fmt::format(
            "{}:{}: the header \"{}\" lacks the column{} {}: expected a header naming the "
            "columns t (s) and theta, such as \"t,theta\"",
            source, line_no, line, (!t_col && !th_col) ? "s" : "",
            !t_col && !th_col ? "'t' and 'theta'" : (!t_col ? "'t'" : "'theta'")));
      }
      needed = std::max(*t_col, *th_col) + 1;
      continue;
    }
    if (fields.size() < needed) {
      throw InputError(fmt::format(
          "{}:{}: {} field(s), but t is column {} and theta column {} of the header (line {})",
          source, line_no, fields.size(), *t_col + 1, *th_col + 1, header_line));
    }
    const double ti = Number(fields[*t_col], source, line_no, "t");
    const double thi = Number(fields[*th_col], source, line_no, "theta") * to_rad + o.offset_rad;
    if (!(std::abs(thi) <= kMaxSwingAngle)) {
      throw InputError(fmt::format(
          "{}:{}: theta = {} is {:.6g} rad from hanging: a free swing stays within 2 pi of it "
          "(check {}, {} and {})",
          source, line_no, fields[*th_col], thi, o.units_name, o.counts_per_rev_name,
          o.offset_name));
    }
    if (!th.empty() && std::abs(thi - th.back()) > std::numbers::pi) {
      throw InputError(fmt::format(
          "{}:{}: theta jumps by {:.6g} rad from the previous sample (line {}): more than pi "
          "between samples is a wrapped angle or a pendulum going over the top, not a swing",
          source, line_no, thi - th.back(), lines.back()));
    }
    if (!t.empty() && !(ti > t.back())) {
      throw InputError(
          fmt::format("{}:{}: t = {} s does not increase (the previous sample, line "
                      "{}, is at {} s)",
                      source, line_no, fields[*t_col], lines.back(), t.back()));
    }
    t.push_back(ti);
    th.push_back(thi);
    lines.push_back(line_no);
  }
  if (header_line == 0) {
    throw InputError(fmt::format("{}: empty: expected a header \"t,theta\" and samples", source));
  }
  if (t.size() < kMinSwingSamples) {
    throw InputError(fmt::format("{}: {} sample(s); the fit needs at least {}", source, t.size(),
                                 kMinSwingSamples));
  }
  // uniform sampling: every step against the mean step, then every time stamp
  // against the least-squares line t = a + i h (slow clock drift passes the
  // first test, not the second: the fit puts sample i at t0 + i h)
  const double mean = (t.back() - t.front()) / static_cast<double>(t.size() - 1);
  for (std::size_t i = 1; i < t.size(); ++i) {
    const double step = t[i] - t[i - 1], dev = std::abs(step - mean) / mean;
    if (dev > o.max_step_deviation) {
      throw InputError(fmt::format(
          "{}:{}: sampling step {:.6g} s differs from the record's mean step {:.6g} s by {:.1f}% "
          "(tolerance {:.1f}%); the fit needs uniform sampling",
          source, lines[i], step, mean, 100.0 * dev, 100.0 * o.max_step_deviation));
    }
  }
  const double n = static_cast<double>(t.size()), i_mean = 0.5 * (n - 1.0);
  double t_mean = 0.0, sit = 0.0, sii = 0.0;
  for (double ti : t) t_mean += ti / n;
  for (std::size_t i = 0; i < t.size(); ++i) {
    const double di = static_cast<double>(i) - i_mean;
    sit += di * (t[i] - t_mean);
    sii += di * di;
  }
  const double slope = sit / sii;
  std::size_t worst = 0;
  double worst_off = 0.0;
  for (std::size_t i = 0; i < t.size(); ++i) {
    const double off =
        std::abs(t[i] - (t_mean + (static_cast<double>(i) - i_mean) * slope)) / slope;
    if (off > worst_off) worst_off = off, worst = i;
  }
  if (worst_off > kMaxGridOffset) {
    throw InputError(fmt::format(
        "{}:{}: t = {:.9g} s is {:.2f} sample periods off the uniform grid through the record's "
        "time stamps (tolerance {}): the clock drifts, and the fit needs uniform sampling",
        source, lines[worst], t[worst], worst_off, kMaxGridOffset));
  }
  SwingRecord rec;
  rec.t0_s = t.front();
  rec.period_s = mean;
  rec.theta_rad = std::move(th);
  rec.source = std::string(source);
  CheckSwingRecord(rec);
  return rec;
}

SwingRecord LoadSwingCsv(const std::filesystem::path& path, const SwingCsvOptions& options) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) {
    throw InputError(fmt::format("{}: is a directory, not a swing record (CSV)", path.string()));
  }
  return ParseSwingCsv(io_detail::ReadText(path, "swing record"), path.string(), options);
}

std::string FormatSwingCsv(const SwingRecord& r, AngleUnit unit, std::int64_t counts_per_rev) {
  if (unit == AngleUnit::kCounts && counts_per_rev <= 0) {
    throw InputError("writing counts needs the counts per revolution (> 0)");
  }
  std::string out = "t,theta\n";
  out.reserve(out.size() + 32 * r.theta_rad.size());
  const double per_rad = unit == AngleUnit::kRad ? 1.0
                         : unit == AngleUnit::kDeg
                             ? kDegPerRad
                             : static_cast<double>(counts_per_rev) / (2.0 * std::numbers::pi);
  for (std::size_t i = 0; i < r.theta_rad.size(); ++i) {
    const double t = r.t0_s + static_cast<double>(i) * r.period_s;
    const double v = r.theta_rad[i] * per_rad;
    if (!std::isfinite(v) || !std::isfinite(t) || std::abs(v) > 9e15) {
      throw InputError(fmt::format("sample {}: theta {} rad cannot be written in {}", i + 1,
                                   r.theta_rad[i], AngleUnitName(unit)));
    }
    if (unit == AngleUnit::kCounts) {
      out += fmt::format("{:.9g},{}\n", t, std::llround(v));
    } else {
      out += fmt::format("{:.9g},{:.17g}\n", t, v);
    }
  }
  return out;
}

std::string FormatFitCsv(const SwingRecord& r, const std::vector<double>& model) {
  if (model.size() != r.theta_rad.size()) {
    throw InputError(fmt::format("fit CSV: {} model samples for a record of {}", model.size(),
                                 r.theta_rad.size()));
  }
  std::string out = "t,theta,theta_fit,residual\n";
  out.reserve(out.size() + 64 * model.size());
  for (std::size_t i = 0; i < model.size(); ++i) {
    out +=
        fmt::format("{:.9g},{:.17g},{:.17g},{:.6e}\n", r.t0_s + static_cast<double>(i) * r.period_s,
                    r.theta_rad[i], model[i], r.theta_rad[i] - model[i]);
  }
  return out;
}

void WriteFitCsv(const std::filesystem::path& path, const SwingRecord& record,
                 const std::vector<double>& model) {
  const std::string text = FormatFitCsv(record, model);
  std::ofstream f(path);
  f << text;
  if (!f) throw InputError(fmt::format("{}: cannot write", path.string()));
}

}  // namespace cpdip
