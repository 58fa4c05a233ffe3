#pragma once
// The report page: its embedded assets and how its series are decimated,
// shared by `cpdip report`, the live view's page, the Python module's
// cpdip.report and the tests that read the page back.

#include <nlohmann/json.hpp>

#include "cpdip/runtime/log.hpp"

#include <cstddef>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>
#include "cpdip/ident/log_fit.hpp"
#include "cpdip/model/rig.hpp"

namespace cpdip::docs {

/// Min/max buckets per figure (io/decimate.hpp): a series of more than twice
/// this many samples is decimated for the page; its CSV keeps every sample.
inline constexpr std::size_t kReportBuckets = 1000;
/// The animation shows every kFrameStride-th sample (100 frames/s at 1 kHz).
inline constexpr std::size_t kFrameStride = 10;
inline constexpr std::string_view kDecimationText =
    "Each figure's series is decimated by min/max over 1000 equal time buckets: the samples "
    "where any plotted column takes its minimum or maximum in a bucket, and the first and the "
    "last sample, whole rows in time order (series of at most 2000 samples are kept whole). "
    "The CSV beside the page keeps every sample. The animation shows every 10th sample.";

/// A file embedded at build time (cmake/embed.cmake): "report_html",
/// "report_js", "report_css", "uplot_js", "uplot_css".
std::string_view ReportAsset(std::string_view name);

/// `text` with its one `marker` replaced by `with`; NumericalError (an
/// internal fault: a template without its marker) when there is none.
std::string ReplaceOnce(std::string text, std::string_view marker, std::string_view with);

/// What WriteReport wrote: the page, its size, the CSV files beside it.
struct ReportAnswer {
  std::filesystem::path page;
  std::size_t bytes = 0;
  std::vector<std::string> csv;
  double seconds = 0.0;
  nlohmann::json decimation;
};
/// A calibration for the report (`cpdip report --calibration RUN.log`): a
/// logged run, the fit of rig keys to it (made with LogFitOptions::series)
/// and, when the run's scenario was given, docs::CalibrationJson's ranges.
struct ReportCalibration {
  const RunRecord* run = nullptr;
  const LogFit* fit = nullptr;
  std::size_t skipped = 0;          ///< periods outside the loop's run (LoadedRun)
  nlohmann::json ranges = nullptr;  ///< CalibrationJson, or null
  /// the run's events on its time axis (a log's: arms, trips, and each
  /// parameter change applied, refused or reverted; CalibrationEvents), or null
  nlohmann::json events = nullptr;
};
/// The events of a log as the report marks them: [{t, kind, text}], kind
/// "arm", "trip", "applied", "refused", "reverted".
nlohmann::json CalibrationEvents(const runlog::Scan& scan);

/// `cpdip report`: DIR/report.html (the pipeline of ReproduceDocument as
/// figures, self-contained) and the CSV of every figure in `dir` (created);
/// `version` names the build on the page; `calibration` (optional) adds its
/// section (DIR/calibration.csv: each fitted period's reading as logged, on
/// the fitted and on the start rig, and the residual). InputError (naming
/// `basin_grid_name`) for a basin grid outside 2..201 or a folder that cannot be written.
ReportAnswer WriteReport(const Rig& rig, const std::filesystem::path& dir, int basin_grid,
                         const std::string& version,
                         const std::string& basin_grid_name = "--basin-grid",
                         const ReportCalibration* calibration = nullptr);

/// The page: the template with the assets and `data` inlined.
std::string ReportHtml(const nlohmann::json& data);

}  // namespace cpdip::docs
