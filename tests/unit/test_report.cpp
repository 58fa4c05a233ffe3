// Figures: min/max decimation, the CSV column reader, `cpdip report` and
// `cpdip plot` as a user runs them (the browser tests in web/test/ read the
// page and the figures back in Chromium).

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include "cli_run.hpp"
#include "cpdip/core/error.hpp"
#include "cpdip/io/csv_table.hpp"
#include "cpdip/io/decimate.hpp"
#include "cpdip/swingup/setup.hpp"

namespace cpdip {
namespace {

namespace fs = std::filesystem;
using testing::RunCli;
using testing::Slurp;

fs::path Scratch(const std::string& name) {
  const fs::path p =
      fs::temp_directory_path() / ("cpdip_report_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(p);
  fs::create_directories(p);
  return p;
}

std::vector<std::span<const double>> Spans(const std::vector<std::vector<double>>& c) {
  return {c.begin(), c.end()};
}

// 16 s at 1024 Hz of a slow sine with a one-sample spike, a second column of
// seeded noise, 1024 buckets: on this grid the bucket arithmetic is exact in
// binary (sample i is in bucket i / 16), so every bucket's extremes can be
// checked against the samples it holds; the spike must survive
TEST(Decimate, KeepsEveryBucketsExtremesAndTheNarrowestPeak) {
  const std::size_t n = 16385, buckets = 1024, per = 16;
  std::vector<double> t(n);
  std::vector<std::vector<double>> c(2, std::vector<double>(n));
  std::mt19937_64 rng(7);
  std::normal_distribution<double> noise(0.0, 1.0);
  for (std::size_t i = 0; i < n; ++i) {
    t[i] = static_cast<double>(i) / 1024.0;
    c[0][i] = std::sin(2.0 * std::numbers::pi * 0.3 * t[i]);
    c[1][i] = noise(rng);
  }
  const std::size_t spike = 12347;  // odd: no even subsampling stride lands on it
  c[0][spike] = 5.0;
  const std::vector<std::size_t> keep = MinMaxDecimate(t, Spans(c), buckets);
  ASSERT_TRUE(std::is_sorted(keep.begin(), keep.end()));
  EXPECT_EQ(std::adjacent_find(keep.begin(), keep.end()), keep.end()) << "indices repeat";
  EXPECT_EQ(keep.front(), 0U);
  EXPECT_EQ(keep.back(), n - 1);
  // at most a minimum and a maximum per column per bucket, plus both ends
  EXPECT_LE(keep.size(), 2 * 2 * buckets + 2);
  EXPECT_TRUE(std::binary_search(keep.begin(), keep.end(), spike));
  const auto kept = [&](std::size_t i) { return std::binary_search(keep.begin(), keep.end(), i); };
  for (std::size_t w = 0; w < buckets; ++w) {
    // bucket w: samples 16 w .. 16 w + 15, and the last sample in the last
    const std::size_t first = w * per, last = w + 1 == buckets ? n - 1 : first + per - 1;
    for (std::size_t col = 0; col < 2; ++col) {
      double all_max = -INFINITY, kept_max = -INFINITY, all_min = INFINITY, kept_min = INFINITY;
      for (std::size_t i = first; i <= last; ++i) {
        all_max = std::max(all_max, c[col][i]);
        all_min = std::min(all_min, c[col][i]);
        if (kept(i)) {
          kept_max = std::max(kept_max, c[col][i]);
          kept_min = std::min(kept_min, c[col][i]);
        }
      }
      ASSERT_EQ(kept_max, all_max) << "bucket " << w << " column " << col;
      ASSERT_EQ(kept_min, all_min) << "bucket " << w << " column " << col;
    }
  }
  // plain subsampling to about as many samples would have lost the spike
  const std::size_t stride = (n + keep.size() - 1) / keep.size();
  EXPECT_NE(spike % stride, 0U) << "the spike would survive subsampling by " << stride;
}

TEST(Decimate, KeepsShortSeriesWholeAndRefusesBadInput) {
  std::vector<double> t = {0, 1, 2, 3};
  std::vector<std::vector<double>> c = {{1, 2, 3, 4}};
  EXPECT_EQ(MinMaxDecimate(t, Spans(c), 2).size(), 4U);
  EXPECT_THROW(MinMaxDecimate(t, Spans(c), 0), InputError);
  std::vector<std::vector<double>> shorter = {{1, 2, 3}};
  EXPECT_THROW(MinMaxDecimate(t, Spans(shorter), 1), InputError);
  std::vector<std::vector<double>> nan = {{1, NAN, 3, 4}};
  EXPECT_THROW(MinMaxDecimate(t, Spans(nan), 1), InputError);
  std::vector<double> back = {0, 2, 1, 3};
  EXPECT_THROW(MinMaxDecimate(back, Spans(c), 1), InputError);
  // all at one time: one bucket, its extremes and the ends
  std::vector<double> same(10, 1.0);
  std::vector<std::vector<double>> v = {{3, 1, 4, 1, 5, 9, 2, 6, 5, 3}};
  const auto keep = MinMaxDecimate(same, Spans(v), 2);
  EXPECT_EQ(keep, (std::vector<std::size_t>{0, 1, 5, 9}));
}

TEST(CsvColumns, ReadsByNameAndNamesWhatIsWrong) {
  const fs::path dir = Scratch("csv");
  const fs::path f = dir / "a.csv";
  std::ofstream(f) << "# a comment\nt, x ,y\n0,1.5,2\n\n0.001,-2,1e-3\n";
  const std::vector<std::string> names = {"y", "t"};
  const CsvColumns c = ReadCsvColumns(f, names);
  EXPECT_EQ(c.header, (std::vector<std::string>{"t", "x", "y"}));
  EXPECT_EQ(c.values[0], (std::vector<double>{2, 1e-3}));
  EXPECT_EQ(c.values[1], (std::vector<double>{0, 0.001}));
  const auto message = [&](const std::string& text, std::vector<std::string> cols,
                           bool empty_ok = false) {
    std::ofstream(f) << text;
    try {
      ReadCsvColumns(f, cols, empty_ok);
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message("t,x\n0,1\n", {"z"}).find("no column 'z' (the file has: t, x)"),
            std::string::npos);
  EXPECT_NE(message("t,x\n0,1\n1,abc\n", {"x"}).find("a.csv:3: column 'x': 'abc' is not"),
            std::string::npos);
  EXPECT_NE(message("t,x\n0,1\n1,nan\n", {"x"}).find("'nan' is not a finite number"),
            std::string::npos);
  EXPECT_NE(message("t,x\n0\n", {"t"}).find("a.csv:2: 1 fields, the header has 2"),
            std::string::npos);
  EXPECT_NE(message("", {"t"}).find("empty"), std::string::npos);
  EXPECT_NE(message("t,x\n0,\n", {"x"}).find("'' is not a finite number"), std::string::npos);
  EXPECT_EQ(message("t,x\n0,\n", {"x"}, true), "no error");
  EXPECT_THROW(ReadCsvColumns(dir / "missing.csv", names), InputError);
  fs::remove_all(dir);
}

// the page's data document, as the page reads it
nlohmann::json PageData(const std::string& html) {
  const std::string open = "<script type=\"application/json\" id=\"cpdip-data\">";
  const std::size_t a = html.find(open);
  const std::size_t b = html.find("</script>", a);
  if (a == std::string::npos || b == std::string::npos) return nullptr;
  return nlohmann::json::parse(html.substr(a + open.size(), b - a - open.size()));
}

TEST(ReportCommand, WritesOneSelfContainedPageAndItsCsvFiles) {
  const fs::path dir = Scratch("page");
  const testing::Result r = RunCli("report --basin-grid 5 --json --out " + dir.string());
  ASSERT_EQ(r.code, 0) << r.err;
  const nlohmann::json j = nlohmann::json::parse(r.out);
  const std::string html = Slurp(dir / "report.html");
  EXPECT_EQ(j["bytes"].get<std::size_t>(), html.size());
  EXPECT_LT(html.size(), 10'000'000U);
  // nothing to fetch: no element points elsewhere, and the policy forbids it
  // (a plain search: std::regex trips GCC 12's -Wmaybe-uninitialized at -O1)
  for (const char* attr : {"src=", "href="}) {
    for (const char* quote : {"\"", "'", ""}) {
      for (const char* scheme : {"http://", "https://", "//"}) {
        const std::string bad = std::string(attr) + quote + scheme;
        EXPECT_EQ(html.find(bad), std::string::npos) << bad;
      }
    }
  }
  EXPECT_NE(html.find("Content-Security-Policy\" content=\"default-src 'none'"), std::string::npos);
  EXPECT_EQ(html.find("{{"), std::string::npos) << "a template marker left in the page";
  const nlohmann::json data = PageData(html);
  ASSERT_TRUE(data.is_object());
  // the paper's figures, each from a CSV written beside the page
  std::vector<std::string> groups;
  for (const auto& g : data["experiments"]) {
    groups.push_back(g["figure"]);
    for (const auto& run : g["runs"]) {
      const fs::path csv = dir / run["csv"].get<std::string>();
      ASSERT_TRUE(fs::exists(csv)) << csv;
      // the page's series is a subset of the CSV's rows, first and last kept
      const std::vector<std::string> cols = {"t", "x"};
      const CsvColumns c = ReadCsvColumns(csv, cols);
      const auto& t = run["series"]["t"];
      ASSERT_GE(t.size(), 2U);
      EXPECT_EQ(t.front().get<double>(), c.values[0].front());
      EXPECT_EQ(t.back().get<double>(), c.values[0].back());
      EXPECT_EQ(run["rows"].get<std::size_t>(), c.values[0].size());
      EXPECT_LE(t.size(), std::min<std::size_t>(c.values[0].size(), 4 * 2 * 1000 + 2));
    }
  }
  EXPECT_EQ(groups, (std::vector<std::string>{"Fig. 3", "Fig. 6", "Fig. 7", "Fig. 7 (literal)",
                                              "Fig. 8", "Swing-up"}));
  // the swing-up: the simulated run from hanging beside its plan, which
  // starts at the hanging rest and ends at the upright rest, and the band on
  // x is the rail's travel
  const nlohmann::json& sw = data["experiments"].back();
  ASSERT_EQ(sw["runs"].size(), 2U);
  EXPECT_EQ(sw["runs"][0]["id"], "swingup");
  EXPECT_FALSE(sw["runs"][0]["fell"].get<bool>());
  EXPECT_EQ(sw["runs"][1]["id"], "swingup-plan");
  const CsvColumns plan = ReadCsvColumns(dir / "swingup-plan.csv",
                                         std::vector<std::string>{"t", "x", "th1", "th2", "u"});
  EXPECT_EQ(plan.values[2].front(), std::numbers::pi);
  EXPECT_EQ(plan.values[2].back(), 0.0);
  EXPECT_EQ(plan.values[0].back(), swingup::SwingupSpec{}.duration_s);  // the preset's T
  EXPECT_EQ(sw["bands"]["x"], (nlohmann::json{-0.5, 0.5}));
  // the basin grid as asked, every cell a fall time or balanced (null)
  ASSERT_EQ(data["basin"]["fell_at_s"].size(), 5U);
  for (const auto& row : data["basin"]["fell_at_s"]) EXPECT_EQ(row.size(), 5U);
  EXPECT_TRUE(fs::exists(dir / "basin.csv"));
  // the loop transfer function: |L| falls through 0 dB where the margins say
  const auto& f = data["frequency"];
  const double wc = f["margins"]["gain_crossover_rad_s"].get<double>();
  const auto& w = f["omega_rad_s"];
  const auto& mag = f["mag_db"];
  for (std::size_t i = 1; i < w.size(); ++i) {
    if (w[i - 1].get<double>() <= wc && wc <= w[i].get<double>()) {
      // a 0 dB crossing brackets the crossover (the grid is 120 points/decade)
      EXPECT_LE(std::min(mag[i - 1].get<double>(), mag[i].get<double>()), 0.05);
      EXPECT_GE(std::max(mag[i - 1].get<double>(), mag[i].get<double>()), -0.05);
    }
  }
  fs::remove_all(dir);
}

TEST(ReportCommand, RefusesBadOptions) {
  const testing::Result grid = RunCli("report --basin-grid 1 --out /tmp/cpdip_never");
  EXPECT_EQ(grid.code, 2);
  EXPECT_NE(grid.err.find("--basin-grid 1: expected 2 to 201"), std::string::npos) << grid.err;
  const fs::path file = Scratch("file") / "a_file";
  std::ofstream(file) << "x";
  const testing::Result out = RunCli("report --out " + file.string());
  EXPECT_EQ(out.code, 2);
  EXPECT_NE(out.err.find("cannot create the folder"), std::string::npos) << out.err;
  // a calibration's options: the run's file is what is checked first
  for (const auto& [args, want] : std::vector<std::pair<std::string, std::string>>{
           {"--fit actuator.newton_per_volt", "give the logged run too"},
           {"--calibration /nonexistent.log --fit actuator.newton_per_volt", "/nonexistent.log"},
           {"--calibration a.log --calibration-csv b.csv --fit actuator.newton_per_volt",
            "give --calibration or --calibration-csv, not both"},
           {"--calibration-csv " + file.string(), "--fit KEY,...: expected the rig keys"}}) {
    const testing::Result r = RunCli("report --out /tmp/cpdip_never " + args);
    EXPECT_EQ(r.code, 2) << args;
    EXPECT_NE(r.err.find(want), std::string::npos) << args << ": " << r.err;
  }
  EXPECT_FALSE(fs::exists("/tmp/cpdip_never"));
}

TEST(PlotCommand, SaysWhichToolIsMissing) {
  const fs::path dir = Scratch("tool");
  std::ofstream(dir / "a.csv") << "t,x\n0,1\n0.001,2\n0.002,0\n";
  // no gnuplot on this PATH: exit 6 naming the program and its package
  const testing::Result r =
      RunCli("plot " + (dir / "a.csv").string(), "PATH=" + (dir / "empty").string());
  EXPECT_EQ(r.code, 6) << r.err;
  EXPECT_NE(r.err.find("gnuplot is needed and was not found (Debian: apt-get install gnuplot-nox)"),
            std::string::npos)
      << r.err;
  // simulate --out still writes its run, and warns about the figure
  const testing::Result s =
      RunCli("simulate --preset fig6 --duration 0.1 --out " + (dir / "run").string(),
             "PATH=" + (dir / "empty").string());
  EXPECT_EQ(s.code, 0) << s.err;
  EXPECT_TRUE(fs::exists(dir / "run" / "trajectory.csv"));
  EXPECT_FALSE(fs::exists(dir / "run" / "trajectory.svg"));
  EXPECT_NE(s.err.find("warning: no trajectory.svg"), std::string::npos) << s.err;
  fs::remove_all(dir);
}

}  // namespace
}  // namespace cpdip
