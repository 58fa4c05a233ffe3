#pragma once
// The subcommands of `cpdip`, each registered on the CLI11 application by the
// file that implements it.

#include <CLI/CLI.hpp>

namespace cpdip::cli {

void AddModelCommands(CLI::App& app);     // dynamics, linearize, params
void AddReproduceCommand(CLI::App& app);  // reproduce
void AddCircuitCommand(CLI::App& app);    // circuit
void AddLqrCommand(CLI::App& app);        // lqr
void AddSimulateCommands(CLI::App& app);  // simulate, batch
void AddIdentifyCommand(CLI::App& app);   // identify, identify synth
void AddRunCommands(CLI::App& app);       // run, plant serve, rt-check
void AddLogCommand(CLI::App& app);        // log check | recover | export
void AddReportCommand(CLI::App& app);     // report
void AddPlotCommand(CLI::App& app);       // plot
void AddStudyCommand(CLI::App& app);      // study drive
void AddReachCommands(CLI::App& app);     // roa, montecarlo, tune
void AddSwingupCommand(CLI::App& app);    // swingup plan
void AddCodegenCommand(CLI::App& app);    // codegen controller
void AddPilCommand(CLI::App& app);        // pil
void AddKalmanCommand(CLI::App& app);     // kalman
void AddExciteCommand(CLI::App& app);     // excite
void AddParamCommand(CLI::App& app);      // param list | get | set

}  // namespace cpdip::cli
