#pragma once
// Helpers shared by the subcommands of the `cpdip` program: list parsing,
// rig loading, JSON output that never carries NaN, matrix tables.

#include <nlohmann/json.hpp>

#include <Eigen/Core>
#include <complex>
#include <string>
#include <string_view>
#include <vector>

#include "cpdip/codegen/controller.hpp"
#include "cpdip/docs/format.hpp"
#include "cpdip/docs/run_record.hpp"
#include "cpdip/ident/log_fit.hpp"
#include "cpdip/io/scenario_file.hpp"
#include "cpdip/model/rig.hpp"
#include "cpdip/numerics/spectral.hpp"

namespace CLI {
class App;
}

namespace cpdip::cli {

// the documents both fronts emit (the program and the Python module)
using namespace cpdip::docs;  // NOLINT(google-build-using-namespace)

/// Parses "a,b,c" into exactly `count` finite numbers (count 0: any number
/// of them); throws InputError naming `option` and the bad item.
std::vector<double> ParseNumberList(std::string_view option, std::string_view text,
                                    std::size_t count, bool allow_inf = false);

/// The rig of `--params FILE`, or the built-in default when `path` is empty.
Rig LoadRigOption(const std::string& path);
/// `--params FILE` over a scenario: its rig replaced, and a swing-up's plan
/// and gains made again for that rig (ReplaceRig: a plan is its rig's).
void SetRigOption(Scenario& scenario, const std::string& path);

/// The scenario of a file or a preset (fig6 when neither), on the rig of
/// --params (a preset made for it: a swing-up planned once), with the
/// --gain, --x0, --duration and --ideal overrides of `simulate` (empty or
/// false: none); InputError naming the option otherwise.
Scenario ResolveScenario(const std::string& file, const std::string& preset,
                         const std::string& gain, const std::string& x0, double duration,
                         bool duration_given, bool ideal, const std::string& estimator = "",
                         const std::string& params = "");
/// What a generated controller is made from (`codegen controller`, `pil`):
/// ResolveScenario's scenario, refused when it replans (a board runs no
/// IPOPT), and its spec, whose command line is `cpdip codegen controller`
/// with these options, `--precision PRECISION` and then `tail`.
struct CodegenInputs {
  Scenario scenario;
  codegen::ControllerSpec spec;
};
CodegenInputs ResolveCodegenInputs(const std::string& file, const std::string& preset,
                                   const std::string& params, const std::string& estimator,
                                   const std::string& precision, const std::string& tail);
/// --estimator filters|kalman|ekf|tvkf on a command that runs the controller
void AddEstimatorOption(CLI::App* command, std::string& estimator);

/// A logged run's fit as `identify --log|--csv` and `report --calibration`
/// make it: the run read from `log` (a `run --log` file) or `csv` (its
/// export or a trajectory.csv), exactly one of them; the fit started from
/// `params`, else the log's own rig, else the built-in one; `keys` "a,b,...".
struct LoggedRunFit {
  LoadedRun loaded;
  Rig start;
  LogFit fit;
};
LoggedRunFit FitLoggedRun(const std::string& log, const std::string& csv, const std::string& params,
                          const std::string& keys, LogFitOptions options,
                          std::string_view log_option = "--log",
                          std::string_view csv_option = "--csv");

/// "cpdip 0.1.0 (revision 2fa56b2c1d3e)": the version and the git revision
/// the program was built from (`cpdip --version`, the runtime log's header).
std::string VersionText();

/// Thrown by a command that has printed its output and must exit with
/// `code` (5: `cpdip run` ended by a trip); main returns it.
struct ExitStatus {
  int code = 0;
};

/// Writes `doc` to stdout, indented; throws NumericalError if any number in
/// it is not finite (stdout never carries NaN or inf).
void EmitJson(const nlohmann::json& doc);

}  // namespace cpdip::cli
