// cpdip: the command-line front end of the cpdip toolkit.
//
// Exit codes: 0 success; 2 bad input (options, files, values), message on
// stderr; 3 a numerical failure that was caught instead of printing NaN;
// 4 an internal error; 5 `cpdip run` ended by a supervisor trip; 6 a
// program cpdip runs is missing or failed (`cpdip plot`'s gnuplot); 7
// `cpdip run` against a network plant that never answered (not one valid
// measurement); 1 `cpdip log check` found a damaged log; 130 stopped by
// Ctrl-C, the output partial.

#include <fmt/format.h>
#include <CLI/CLI.hpp>

#include <cstdio>
#include <exception>
#include <iostream>
#include <string>

#include "cli_util.hpp"
#include "cluster.hpp"
#include "commands.hpp"
#include "cpdip/core/error.hpp"
#include "plot.hpp"

namespace {
// joins the MPI job first (when started by mpirun or srun) and leaves it last
struct ClusterGuard {
  ClusterGuard(int* argc, char*** argv) { cpdip::cli::InitCluster(argc, argv); }
  ~ClusterGuard() { cpdip::cli::FinalizeCluster(); }
  ClusterGuard(const ClusterGuard&) = delete;
  ClusterGuard& operator=(const ClusterGuard&) = delete;
};
}  // namespace

int main(int argc, char** argv) {
  const ClusterGuard cluster(&argc, &argv);
  // under MPI only rank 0 speaks: the other ranks' errors are the same
  std::ostream null_stream(nullptr);
  std::ostream& err = cpdip::cli::ClusterRoot() ? std::cerr : null_stream;
  CLI::App app{
      "cpdip: the cart-pole double inverted pendulum toolkit (Yaren & Kizir's power-based "
      "modelling, circuits, LQR, simulation).\nState order [x, th1, th2, xd, th1d, th2d] in m, "
      "rad, m/s, rad/s; th1 from the upward vertical, th2 relative to link 1, CCW positive; "
      "u = -Kx.",
      "cpdip"};
  app.set_version_flag("--version", cpdip::cli::VersionText(),
                       "print the version and the source revision, then exit");
  app.require_subcommand(1);
  cpdip::cli::AddModelCommands(app);
  cpdip::cli::AddCircuitCommand(app);
  cpdip::cli::AddLqrCommand(app);
  cpdip::cli::AddSimulateCommands(app);
  cpdip::cli::AddIdentifyCommand(app);
  cpdip::cli::AddReproduceCommand(app);
  cpdip::cli::AddRunCommands(app);
  cpdip::cli::AddLogCommand(app);
  cpdip::cli::AddReportCommand(app);
  cpdip::cli::AddPlotCommand(app);
  cpdip::cli::AddStudyCommand(app);
  cpdip::cli::AddReachCommands(app);
  cpdip::cli::AddSwingupCommand(app);
  cpdip::cli::AddCodegenCommand(app);
  cpdip::cli::AddPilCommand(app);
  cpdip::cli::AddKalmanCommand(app);
  cpdip::cli::AddExciteCommand(app);
  cpdip::cli::AddParamCommand(app);
  if (argc > 1 && argv[1][0] != '-') {
    bool known = false;
    std::string names;
    for (const CLI::App* sub : app.get_subcommands({})) {
      known = known || sub->get_name() == argv[1];
      names += (names.empty() ? "" : ", ") + sub->get_name();
    }
    if (!known) {
      err << "cpdip: unknown command \"" << argv[1] << "\"; expected one of: " << names << '\n';
      return 2;
    }
  }
  try {
    app.parse(argc, argv);
  } catch (const cpdip::cli::ExitStatus& e) {
    std::cout.flush();
    return e.code;
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::Error& e) {
    err << "cpdip: " << e.what() << "\n(run 'cpdip --help' or 'cpdip COMMAND --help')\n";
    return 2;
  } catch (const cpdip::InputError& e) {
    err << "cpdip: " << e.what() << '\n';
    return 2;
  } catch (const cpdip::cli::ToolError& e) {
    err << "cpdip: " << e.what() << '\n';
    return 6;
  } catch (const cpdip::NumericalError& e) {
    err << "cpdip: numerical failure: " << e.what() << '\n';
    return 3;
  } catch (const std::exception& e) {
    err << "cpdip: internal error: " << e.what() << '\n';
    return 4;
  }
  std::cout.flush();
  if (!std::cout) {
    err << "cpdip: could not write the output\n";
    return 2;
  }
  return 0;
}
