// The `cpdip` program as a user runs it: JSON contracts, tables, refusals with
// a non-zero exit and a message on stderr, never NaN on stdout.

#include <fmt/format.h>
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <numbers>
#include <sstream>
#include <string>
#include <vector>

#include "cli_run.hpp"
#include "cpdip/core/error.hpp"
#include "cpdip/io/rig_file.hpp"
#include "cpdip/model/euler_lagrange.hpp"

namespace cpdip {
namespace {

using testing::Result;
using testing::RunCli;
using testing::RunCliCached;
using testing::Slurp;

std::filesystem::path WriteTemp(const std::string& name, const std::string& text) {
  const auto p = std::filesystem::temp_directory_path() / name;
  std::ofstream(p) << text;
  return p;
}

TEST(Cli, DynamicsJsonEqualsTheLibrary) {
  const Result r = RunCli("dynamics --state=-0.6,1.2,-0.4,0.5,-2,3 --force=2.5 --json");
  ASSERT_EQ(r.code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  ASSERT_EQ(j.at("xdot").size(), 6u);
  State x;
  x << -0.6, 1.2, -0.4, 0.5, -2, 3;
  const State f = EulerLagrangeModel(DefaultRig()).Derivative(x, 2.5);
  // JSON carries 17 significant digits: the numbers come back exactly
  for (int i = 0; i < 6; ++i) EXPECT_EQ(j["xdot"][i].get<double>(), f[i]);
}

TEST(Cli, DynamicsTableIsReadable) {
  const Result r = RunCli("dynamics --state=0,0.1,0,0,0,0");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("dth1d /dt"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("rad/s^2"), std::string::npos) << r.out;
}

TEST(Cli, LinearizeJsonContract) {
  for (const char* eq : {"upright", "down", "up-down", "down-up"}) {
    const Result r = RunCli(std::string("linearize --equilibrium ") + eq + " --json");
    ASSERT_EQ(r.code, 0) << r.err;
    const auto j = nlohmann::json::parse(r.out);
    ASSERT_EQ(j.at("A").size(), 6u);
    for (const auto& row : j["A"]) EXPECT_EQ(row.size(), 6u);
    EXPECT_EQ(j.at("B").size(), 6u);
    ASSERT_EQ(j.at("eigenvalues").size(), 6u);
    for (const auto& z : j["eigenvalues"]) {
      EXPECT_TRUE(z.contains("re") && z.contains("im"));
    }
  }
}

TEST(Cli, ParamsPrintsAFileThatChecksAndReadsBack) {
  const Result printed = RunCli("params");
  ASSERT_EQ(printed.code, 0) << printed.err;
  const auto path = WriteTemp("cpdip_cli_params.toml", printed.out);
  const Result checked = RunCli("params --check " + path.string());
  EXPECT_EQ(checked.code, 0) << checked.err;
  EXPECT_NE(checked.out.find(": ok"), std::string::npos);
  // and the rig it describes is the built-in one, key for key
  const Result j1 = RunCli("params --json"), j2 = RunCli("params --json --params " + path.string());
  EXPECT_EQ(nlohmann::json::parse(j1.out), nlohmann::json::parse(j2.out));
  std::filesystem::remove(path);
}

TEST(Cli, ParamsFileChangesTheModel) {
  Rig rig = DefaultRig();
  rig.cart.mass_kg = 2.0;
  const auto path = WriteTemp("cpdip_cli_heavy.toml", FormatRig(rig));
  const Result r =
      RunCli("dynamics --state=0,0,0,0,0,0 --force=1 --json --params " + path.string());
  ASSERT_EQ(r.code, 0) << r.err;
  // at rest and upright, point-mass links do not resist a horizontal push at
  // first (the rods turn under them): xdd = F / m0, the cart-pole closed form
  // xdd = F / (m0 + m sin^2 th) at th = 0; a few roundings of a 3x3 solve
  EXPECT_NEAR(nlohmann::json::parse(r.out)["xdot"][3].get<double>(), 1.0 / 2.0, 8e-16);
  std::filesystem::remove(path);
}

struct Refusal {
  std::string args;
  std::string message;
};

TEST(Cli, BadInputExitsNonZeroWithAMessage) {
  std::string bad_rig = FormatRig(DefaultRig(), false);
  const auto at = bad_rig.find("mass = 0.096");
  bad_rig.replace(at, 12, "mass = -3");
  const auto line = std::to_string(1 + std::count(bad_rig.begin(), bad_rig.begin() + at, '\n'));
  const auto bad = WriteTemp("cpdip_cli_bad.toml", bad_rig);
  const std::vector<Refusal> cases = {
      {"dynamics --state=0,0,0", "--state: expected 6 comma-separated numbers, got 3"},
      {"dynamics --state=0,0,x,0,0,0", "--state: item 3 \"x\" is not a number"},
      {"dynamics --state=0,0,inf,0,0,0", "expected a finite number"},
      {"dynamics --state=0,0,nan,0,0,0", "expected a finite number"},
      {"dynamics", "--state is required"},
      {"dynamics --state=0,0,0,0,0,0 --force=nan", "--force"},
      {"linearize --equilibrium sideways", "equilibrium \"sideways\""},
      {"linearize --params /nonexistent.toml", "/nonexistent.toml: cannot open"},
      {"params --check " + bad.string(), bad.string() + ":" + line + ": link1.mass = -3"},
      {"dynamics --state=0,0,0,0,0,0 --params " + bad.string(), "link1.mass = -3"},
      {"frobnicate", "unknown command \"frobnicate\""},
      {"", "subcommand"},
  };
  for (const Refusal& c : cases) {
    const Result r = RunCli(c.args);
    EXPECT_EQ(r.code, 2) << c.args;
    EXPECT_NE(r.err.find(c.message), std::string::npos) << c.args << "\nstderr: " << r.err;
    EXPECT_EQ(r.out.find("nan"), std::string::npos) << c.args;
  }
  std::filesystem::remove(bad);
}

TEST(Cli, ReproduceReportsTheRigAndThePoles) {
  const Result r = RunCliCached("reproduce");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("assumptions"), std::string::npos);
  EXPECT_NE(r.out.find("open-loop poles"), std::string::npos);
  const Result j = RunCliCached("reproduce --json");
  ASSERT_EQ(j.code, 0) << j.err;
  const auto doc = nlohmann::json::parse(j.out);
  EXPECT_EQ(doc["stages"]["linearization"]["poles"]["upright"].size(), 6u);
  // stage 3: Table 2 beside the printed values, and the exact circuit
  EXPECT_EQ(doc["stages"]["circuit"]["table2"].size(), 12u);
  EXPECT_EQ(doc["stages"]["circuit"]["table2"][4]["printed"], "6.6388 F");
  EXPECT_NE(r.out.find("Stage 3"), std::string::npos);
}

}  // namespace
}  // namespace cpdip

namespace cpdip {
namespace {

TEST(CliCircuit, JsonContractForBothModes) {
  for (const char* args : {"circuit --json", "circuit --mode paper --json",
                           "circuit --mode exact --equilibrium down --json"}) {
    const Result r = RunCli(args);
    ASSERT_EQ(r.code, 0) << args << r.err;
    const auto j = nlohmann::json::parse(r.out);
    for (const char* key : {"mode", "elements", "A", "B", "warnings"}) {
      EXPECT_TRUE(j.contains(key)) << args << " lacks " << key;
    }
    for (const char* e :
         {"L1", "L2", "L3", "C1", "C2", "C3", "R1", "R2", "R3", "m12", "m13", "m23"}) {
      EXPECT_TRUE(j["elements"].contains(e)) << args << " lacks " << e;
    }
    EXPECT_EQ(j["A"].size(), 6u);
    EXPECT_EQ(j["B"].size(), 6u);
  }
  const auto exact = nlohmann::json::parse(RunCli("circuit --mode exact --json").out);
  EXPECT_TRUE(exact["elements"]["C1"].is_null());  // infinite: JSON has no inf
  EXPECT_LT(exact["elements"]["C2"].get<double>(), 0.0);
  const auto paper = nlohmann::json::parse(RunCli("circuit --json").out);
  EXPECT_EQ(paper["mode"], "paper");
  EXPECT_FALSE(paper["warnings"].empty());
}

TEST(CliCircuit, TableIsLaidOutLikeTable2) {
  const Result r = RunCli("circuit");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("1/(m1 g l1)"), std::string::npos);
  EXPECT_NE(r.out.find("6.63878 F"), std::string::npos);
  EXPECT_NE(r.out.find("warning:"), std::string::npos);
}

TEST(CliCircuit, SpiceFileRunsInNgspice) {
  const auto dir = std::filesystem::temp_directory_path();
  const auto cir = dir / ("cpdip_cli_" + std::to_string(::getpid()) + ".cir");
  const auto out = dir / ("cpdip_cli_" + std::to_string(::getpid()) + ".txt");
  const Result r = RunCli("circuit --mode exact --equilibrium down --spice " + cir.string() +
                          " --spice-output " + out.string() + " --t-stop 0.05 --x0=0,0.1,0,0,0,0");
  ASSERT_EQ(r.code, 0) << r.err;
  const std::string cmd = "ngspice -b " + cir.string() + " >/dev/null 2>&1";
  ASSERT_EQ(std::system(cmd.c_str()), 0);
  std::ifstream in(out);
  std::string first;
  std::getline(in, first);
  double t = -1, q1 = -1, t2 = -1, q2 = -1;
  std::istringstream(first) >> t >> q1 >> t2 >> q2;
  EXPECT_EQ(t, 0.0);
  // x0 = [0, th1 = 0.1, th2 = 0]: the charges are [x, th1, th1 + th2]
  EXPECT_NEAR(q2, 0.1, 1e-9);
  std::filesystem::remove(cir);
  std::filesystem::remove(out);
}

TEST(CliDynamics, BraytonMoserFormAgreesWithEulerLagrange) {
  const auto el =
      nlohmann::json::parse(RunCli("dynamics --state=0,0.3,-0.2,0.1,0.5,-1 --force=1 --json").out);
  const Result r = RunCli("dynamics --form bm --state=0,0.3,-0.2,0.1,0.5,-1 --force=1 --json");
  ASSERT_EQ(r.code, 0) << r.err;
  const auto bm = nlohmann::json::parse(r.out);
  EXPECT_EQ(bm["form"], "bm");
  for (int i = 0; i < 6; ++i) {
    // x = 0, so the virtual capacitor exerts no force: round-off only
    EXPECT_NEAR(bm["xdot"][i].get<double>(), el["xdot"][i].get<double>(), 1e-12);
  }
}

TEST(CliCircuit, BadInputIsRefused) {
  const std::vector<Refusal> cases = {
      {"circuit --mode spice", "circuit mode \"spice\""},
      {"circuit --mode paper --equilibrium down", "upright equilibrium only"},
      {"circuit --equilibrium sideways --mode exact", "equilibrium \"sideways\""},
      {"circuit --x0=0,0,0,0,0,0", "give --spice FILE too"},
      {"circuit --mode exact --spice /nonexistent/dir/x.cir", "cannot write the netlist"},
      {"circuit --mode exact --spice /tmp/cpdip_bad.cir --t-stop -1", "0 < t_step <= t_stop"},
      {"dynamics --form bm --state=0,1.7,0,0,0,0", "outside the Brayton-Moser domain"},
      {"dynamics --form bm --state=0,1.0,0.8,0,0,0", "th1 + th2 = 1.8 rad"},
      {"dynamics --form xy --state=0,0,0,0,0,0", "--form xy"},
  };
  for (const Refusal& c : cases) {
    const Result r = RunCli(c.args);
    EXPECT_EQ(r.code, 2) << c.args;
    EXPECT_NE(r.err.find(c.message), std::string::npos) << c.args << "\nstderr: " << r.err;
  }
}

}  // namespace
}  // namespace cpdip

namespace cpdip {
namespace {

TEST(CliLqr, JsonContractAndThePapersDefaults) {
  const Result r = RunCli("lqr --json");
  ASSERT_EQ(r.code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  for (const char* key :
       {"K", "P", "Q", "R", "closed_loop_eigenvalues", "care_residual", "margins"}) {
    EXPECT_TRUE(j.contains(key)) << key;
  }
  EXPECT_EQ(j["K"].size(), 6u);
  EXPECT_EQ(j["P"].size(), 6u);
  EXPECT_EQ(j["R"].get<double>(), 0.01);
  EXPECT_EQ(j["Q"][2][2].get<double>(), 2500.0);
  // K1 = sqrt(Q11 / R) for the free cart integrator: sqrt(10 / 0.01), the
  // paper's 31.6228 (the cart position enters only through its weight)
  EXPECT_NEAR(j["K"][0].get<double>(), std::sqrt(1000.0), 1e-9);
  EXPECT_LE(j["care_residual"].get<double>(), 1e-12);
  EXPECT_TRUE(j["margins"]["gain_upper"].is_null());  // LQR: unbounded
  EXPECT_GE(j["margins"]["phase_deg"].get<double>(), 60.0);
  for (const auto& p : j["closed_loop_eigenvalues"]) EXPECT_LT(p["re"].get<double>(), 0.0);
}

TEST(CliLqr, GivenGainIsAnalysedNotRedesigned) {
  const Result r =
      RunCli("lqr --json --gain=31.6228,-152.2980,-363.5368,28.6113,-40.1372,-25.3043");
  ASSERT_EQ(r.code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_FALSE(j["designed"].get<bool>());
  EXPECT_EQ(j["K"][1].get<double>(), -152.2980);
  EXPECT_TRUE(j["margins"]["closed_loop_stable"].get<bool>());  // docs/paper.md: eq 31 stabilises
  const auto untuned = nlohmann::json::parse(
      RunCli("lqr --json --gain=31.6228,-154.0841,-364.6620,51.1444,-35.3161,-40.3124").out);
  EXPECT_FALSE(untuned["margins"]["closed_loop_stable"].get<bool>());  // and the untuned K not
  EXPECT_TRUE(untuned["P"].is_null());                                 // infinite cost
}

TEST(CliLqr, BrysonDiscreteAndModels) {
  const auto b =
      nlohmann::json::parse(RunCli("lqr --json --bryson=0.3,0.1,0.02,inf,1,1 --umax 10").out);
  EXPECT_NEAR(b["Q"][0][0].get<double>(), 1 / 0.09, 1e-12);
  EXPECT_EQ(b["Q"][3][3].get<double>(), 0.0);
  const auto d = nlohmann::json::parse(RunCli("lqr --json --discrete --ts 0.001").out);
  EXPECT_TRUE(d["discrete"].get<bool>());
  for (const auto& p : d["closed_loop_eigenvalues"]) {
    EXPECT_LT(std::hypot(p["re"].get<double>(), p["im"].get<double>()), 1.0);  // inside |z| < 1
  }
  const auto pc = nlohmann::json::parse(RunCli("lqr --json --model paper-circuit").out);
  EXPECT_LT(pc["K"][0].get<double>(), 0.0);  // erratum 9: eq 23's input enters as -E
  const auto ec = nlohmann::json::parse(RunCli("lqr --json --model exact-circuit").out);
  EXPECT_EQ(ec["K_mechanical"].size(), 6u);
  // a rig without a lag or dead time: no loop with them; a rig with a 2 ms
  // dead time at --ts 0.004 is refused (half a period), at 0.001 analysed
  EXPECT_FALSE(d.contains("drive_dynamics"));
  std::string rig = RunCli("params --plain").out;
  const std::size_t at = rig.find("delay_s = 0.0");
  ASSERT_NE(at, std::string::npos);
  rig.replace(at, 13, "delay_s = 0.002");
  const auto path = WriteTemp("cpdip_lqr_delay.toml", rig);
  const Result half = RunCli("lqr --discrete --ts 0.004 --params " + path.string());
  EXPECT_EQ(half.code, 2);
  EXPECT_NE(half.err.find("actuator.delay_s = 0.002 s is not a whole number of --ts 0.004"),
            std::string::npos)
      << half.err;
  const auto dd =
      nlohmann::json::parse(RunCli("lqr --json --discrete --params " + path.string()).out);
  EXPECT_EQ(dd["drive_dynamics"]["delay_periods"], 2);
  EXPECT_EQ(dd["drive_dynamics"]["states"], 8);
  EXPECT_TRUE(dd["drive_dynamics"]["stable"].get<bool>());
  // and in the MAT file for MATLAB and Octave, beside A and B (only then)
  for (const bool drive : {true, false}) {
    const auto mat = std::filesystem::temp_directory_path() / "cpdip_lqr_drive.mat";
    const Result m = RunCli("lqr --discrete --mat " + mat.string() +
                            (drive ? " --params " + path.string() : std::string()));
    ASSERT_EQ(m.code, 0) << m.err;
    std::ifstream f(mat, std::ios::binary);
    const std::string bytes((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
    for (const char* name : {"A_drive", "B_drive", "K_drive"}) {
      EXPECT_EQ(bytes.find(name) != std::string::npos, drive) << name;
    }
    std::filesystem::remove(mat);
  }
}

TEST(CliLqr, BadInputIsRefused) {
  const std::vector<Refusal> cases = {
      {"lqr --model spring", "--model spring"},
      {"lqr --q=1,2,3", "--q: expected 6"},
      {"lqr --q=1,2,3,4,5,-6", "Q is not positive semi-definite"},
      {"lqr --r 0", "--r 0"},
      {"lqr --r -1", "--r -1"},
      {"lqr --bryson=0.3,0.1,0.02,inf,1,0", "largest error of state 6"},
      {"lqr --bryson=0.3,0.1,0.02,inf,1,1 --q=1,1,1,1,1,1", "without --q and --r"},
      {"lqr --umax 5", "give --bryson too"},
      {"lqr --ts 0.01", "give --discrete too"},
      {"lqr --discrete --ts 0", "--ts 0"},
      {"lqr --gain=1,2,3", "--gain: expected 6"},
      {"lqr --gain=1,2,3,4,5,inf", "expected a finite number"},
      {"lqr --q=0,0,0,0,0,0", "eigenvalues on the imaginary axis"},
  };
  for (const Refusal& c : cases) {
    const Result r = RunCli(c.args);
    EXPECT_EQ(r.code, 2) << c.args;
    EXPECT_NE(r.err.find(c.message), std::string::npos) << c.args << "\nstderr: " << r.err;
    EXPECT_EQ(r.out.find("nan"), std::string::npos) << c.args;
  }
}

TEST(CliReproduce, ControllerStageShowsEveryGainOnEveryModel) {
  const Result r = RunCliCached("reproduce --json");
  ASSERT_EQ(r.code, 0) << r.err;
  const auto s = nlohmann::json::parse(r.out)["stages"]["controller"];
  for (const char* k : {"K_el", "K_paper_circuit", "K_exact_circuit", "K_printed", "K_eq31"}) {
    EXPECT_EQ(s["gains"][k].size(), 6u) << k;
    EXPECT_EQ(s["closed_loops"][k]["el"].size(), 6u) << k;
    EXPECT_EQ(s["closed_loops"][k]["paper_circuit"].size(), 6u) << k;
  }
  // erratum 9: no variant of eqs 22-23 gives the printed K (all > 50% away)
  for (const auto& v : s["erratum9_variants"]) {
    EXPECT_GT(std::min(v["relative_distance"].get<double>(),
                       v["relative_distance_sign_flipped"].get<double>()),
              0.5);
  }
}

}  // namespace
}  // namespace cpdip

namespace cpdip {
namespace {

TEST(CliSimulate, JsonContractAndFiles) {
  const auto dir =
      std::filesystem::temp_directory_path() / ("cpdip_sim_" + std::to_string(::getpid()));
  const Result r = RunCli("simulate --preset fig8 --duration 5 --json --out " + dir.string());
  ASSERT_EQ(r.code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_FALSE(j["fell"].get<bool>());
  EXPECT_TRUE(j["fell_at_s"].is_null());
  for (const char* k : {"x_mm", "th1_deg", "th2_deg", "u_v"}) {
    ASSERT_EQ(j["ranges"][k].size(), 2u) << k;
    EXPECT_LE(j["ranges"][k][0].get<double>(), j["ranges"][k][1].get<double>()) << k;
  }
  EXPECT_LE(j["ranges"]["u_v"][1].get<double>(), 10.0);
  std::ifstream csv(dir / "trajectory.csv");
  std::string header, line;
  std::getline(csv, header);
  EXPECT_EQ(header.rfind("t,x,th1,th2,xd,th1d,th2d,u", 0), 0u) << header;
  int rows = 0;
  while (std::getline(csv, line)) ++rows;
  EXPECT_EQ(rows, 5001);  // 0 .. 5 s at 1 ms
  EXPECT_TRUE(std::filesystem::exists(dir / "summary.json"));
  std::filesystem::remove_all(dir);
}

TEST(CliSimulate, FallIsReportedNotNan) {
  const Result r = RunCli("simulate --preset fig7-literal --json");
  ASSERT_EQ(r.code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_TRUE(j["fell"].get<bool>());
  EXPECT_GT(j["fell_at_s"].get<double>(), 0.0);
  EXPECT_EQ(r.out.find("nan"), std::string::npos);
}

TEST(CliSimulate, ScenarioFileWithAnLqrDesign) {
  const auto path =
      WriteTemp("cpdip_scenario.toml",
                "preset = \"fig6\"\nduration = 3.0\nseed = 7\n"
                "initial_state = [0, 0.03, -0.01, 0, 0, 0]\n"
                "[controller]\nmodel = \"el\"\nq = [10, 100, 2500, 0, 0.1, 0.1]\n"
                "r = 0.01\ndiscrete = true\n[noise]\nvariance = [1e-6, 1e-5, 1e-5]\n");
  const Result r = RunCli("simulate " + path.string() + " --json");
  ASSERT_EQ(r.code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_FALSE(j["fell"].get<bool>());
  EXPECT_EQ(j["seed"].get<int>(), 7);
  // the scenario's [controller] is the same design as `cpdip lqr --discrete`
  const auto lqr = nlohmann::json::parse(RunCli("lqr --discrete --ts 0.001 --json").out);
  for (int i = 0; i < 6; ++i) EXPECT_EQ(j["gain"][i].get<double>(), lqr["K"][i].get<double>());
  std::filesystem::remove(path);
}

TEST(CliSimulate, ScenarioWithBrysonWeights) {
  const auto path = WriteTemp("cpdip_bryson.toml",
                              "duration = 2.0\n[controller]\nbryson = [0.3, 0.1, 0.02, inf, 1, 1]\n"
                              "umax = 10\n");
  const Result r = RunCli("simulate " + path.string() + " --json");
  ASSERT_EQ(r.code, 0) << r.err;
  const auto lqr =
      nlohmann::json::parse(RunCli("lqr --json --bryson=0.3,0.1,0.02,inf,1,1 --umax 10").out);
  const auto j = nlohmann::json::parse(r.out);
  for (int i = 0; i < 6; ++i) EXPECT_EQ(j["gain"][i].get<double>(), lqr["K"][i].get<double>());
  std::filesystem::remove(path);
}

TEST(CliSimulate, BadScenariosAndOptionsAreRefused) {
  const auto bad = [](const std::string& name, const std::string& text) {
    return WriteTemp(name, text).string();
  };
  const std::vector<Refusal> cases = {
      {"simulate --preset fig9", "preset \"fig9\""},
      {"simulate --duration -2", "--duration -2"},
      {"simulate --gain=1,2", "--gain: expected 6"},
      {"simulate /nonexistent.toml", "cannot open the scenario file"},
      {"simulate " + bad("s1.toml", "duraton = 3\n"), "s1.toml:1: unknown key \"duraton\""},
      {"simulate " + bad("s2.toml", "duration = -3\n"), "s2.toml:1: duration = -3"},
      {"simulate " + bad("s3.toml", "initial_state = [0, 1]\n"), "an array of 6 numbers"},
      {"simulate " + bad("s4.toml", "[noise]\nvariance = [1, -1, 0]\n"),
       "s4.toml:2: noise.variance"},
      {"simulate " + bad("s5.toml", "plant = \"spice\"\n"), "one of \"bm\", \"el\""},
      {"simulate " + bad("s6.toml", "[controller]\ngain = [1,2,3,4,5,6]\nr = 1\n"), "not both"},
      {"simulate " + bad("s7.toml", "[controller]\nq = [0,0,0,0,0,0]\n"), "[controller]"},
      {"simulate " + bad("s8.toml", "preset = \"fig9\"\n"), "s8.toml:1: preset \"fig9\""},
      {"simulate " + bad("s9.toml", "seed = 1.5\n"), "a whole number"},
      {"simulate " + bad("s10.toml", "[limits]\nangle_deg = 0\n"), "limits.angle_deg"},
      {"simulate --preset fig6 " + bad("s11.toml", "duration = 1\n"), "not both"},
      {"simulate " + bad("s12.toml", "[controller]\nbryson = [1, 1, 0, 1, 1, 1]\n"),
       "s12.toml:2: controller.bryson: Bryson's rule: largest error of state 3"},
      {"simulate " + bad("s13.toml", "[controller]\numax = 5\n"), "only with controller.bryson"},
      {"simulate --param-at x:controller/K=1,2,3,4,5,6", "--param-at x:controller/K"},
      {"simulate --skip-at 100", "--skip-at 100: expected PERIOD:N"},
      {"simulate --skip-at 100:0", "N >= 1"},
      {"simulate --skip-at -1:2", "--skip-at -1:2"},
      {"simulate --skip-at 10:x", "--skip-at 10:x"},
      {"simulate --duration 1 --skip-at 1000:1",
       "after period 1000: expected at least 1 after a "
       "period from 0 to 999"},
      {"simulate --skip-at 10:5 --skip-at 12:1",
       "periods passed over after period 12: expected a "
       "period that runs, after 10 + 5"},
      {"batch --th1=0:1:0", "FROM:TO:N"},
      {"batch --gains=1,2,3", "--gains: expected 6"},
  };
  for (const Refusal& c : cases) {
    const Result r = RunCli(c.args);
    EXPECT_EQ(r.code, 2) << c.args;
    EXPECT_NE(r.err.find(c.message), std::string::npos) << c.args << "\nstderr: " << r.err;
  }
}

TEST(CliBatch, GridOnAllCores) {
  const Result r =
      RunCli("batch --ideal --duration 1 --th1=-0.05:0.05:3 --th2=-0.05:0.05:2 --json");
  ASSERT_EQ(r.code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["count"].get<int>(), 6);
  EXPECT_EQ(j["fell"].get<int>(), 0);
  EXPECT_EQ(j["runs"][5]["th1_0"].get<double>(), 0.05);
}

TEST(CliReproduce, SimulationStageBesideThePaper) {
  const Result r = RunCliCached("reproduce");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("Stage 5"), std::string::npos);
  EXPECT_NE(r.out.find("-88 .. -55"), std::string::npos);
  EXPECT_NE(r.out.find("leaves out"), std::string::npos);
}

// identify: a synthetic swing written by `identify synth`, fitted back by
// `identify`; the truth is what synth was given (the paper's bottom-locked
// J2, b2 on the rig's top link), the bounds the issue's (1 %, 5 %)
TEST(CliIdentify, SynthThenFitRecoversTheSwingAndUpdatesTheRig) {
  const auto dir =
      std::filesystem::temp_directory_path() / ("cpdip_identify_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const std::string csv = (dir / "top.csv").string();
  Result r = RunCli(
      "identify synth --experiment bottom-locked --noise-std 0.00316 --delay 0.01 "
      "--units counts --out " +
      csv);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("12000 counts/rev"), std::string::npos) << r.out;
  const std::string fit_csv = (dir / "fit.csv").string();
  r = RunCli("identify " + csv +
             " --units counts --counts-per-rev 12000 --mass 0.12 --com 0.15 --json --fit-csv " +
             fit_csv);
  ASSERT_EQ(r.code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  for (const char* key : {"J", "b", "J_ci", "b_ci", "rms_residual_rad", "iterations"}) {
    EXPECT_TRUE(j.contains(key)) << key;
  }
  EXPECT_NEAR(j["J"].get<double>(), 0.002972, 0.01 * 0.002972);
  EXPECT_NEAR(j["b"].get<double>(), 0.000072, 0.05 * 0.000072);
  EXPECT_LT(j["J_ci"][0].get<double>(), j["J"].get<double>());
  EXPECT_GT(j["J_ci"][1].get<double>(), j["J"].get<double>());
  EXPECT_GT(j["iterations"].get<int>(), 0);
  // --fit-csv: the record beside the model; its residuals give the reported RMS
  {
    std::ifstream in(fit_csv);
    std::string line;
    std::getline(in, line);
    EXPECT_EQ(line, "t,theta,theta_fit,residual");
    double sse = 0.0;
    std::size_t rows = 0;
    while (std::getline(in, line)) {
      const double e = std::stod(line.substr(line.rfind(',') + 1));
      sse += e * e;
      ++rows;
    }
    EXPECT_EQ(rows, j["record"]["samples"].get<std::size_t>());
    // residuals printed to 7 digits: the RMS agrees to 1e-6 relative
    EXPECT_NEAR(std::sqrt(sse / static_cast<double>(rows)), j["rms_residual_rad"].get<double>(),
                1e-6 * j["rms_residual_rad"].get<double>());
  }

  // the same record through --experiment and --update-rig: I2 = J2 - m2 l2^2
  const std::string rig = (dir / "rig.toml").string(), in = (dir / "in.toml").string();
  std::ofstream(in) << RunCli("params --plain").out;
  r = RunCli("identify " + csv + " --units counts --counts-per-rev 12000 --experiment " +
             "bottom-locked --update-rig " + in + " --out " + rig + " --json");
  ASSERT_EQ(r.code, 0) << r.err;
  const auto u = nlohmann::json::parse(r.out);
  const Rig updated = LoadRigFile(rig);
  EXPECT_DOUBLE_EQ(updated.link2.inertia_kg_m2, u["J"].get<double>() - 0.12 * 0.15 * 0.15);
  EXPECT_DOUBLE_EQ(updated.link2.friction_n_m_s_per_rad, u["b"].get<double>());
  EXPECT_EQ(u["rig_update"]["link"], "link2");
  std::filesystem::remove_all(dir);
}

TEST(CliIdentify, BadRecordsAndOptionsAreRefused) {
  const std::string bad = WriteTemp("cpdip_bad_swing.csv", "t,theta\n0,1\n0.001,x\n").string();
  struct Refusal {
    std::string args, message;
  };
  const std::vector<Refusal> cases = {
      {"identify", "give a swing record"},
      {"identify " + bad + " --mass 0.1 --com 0.1", "cpdip_bad_swing.csv:3: column 'theta'"},
      {"identify " + bad, "--mass M --com LC"},
      {"identify /nonexistent.csv --mass 0.1 --com 0.1", "cannot open"},
      {"identify " + bad + " --mass 0.1 --com 0.1 --experiment elbow-locked", "not both"},
      {"identify " + bad + " --experiment sideways", "--experiment \"sideways\""},
      {"identify " + bad + " --mass 0.1 --com 0.1 --units grad", "--units \"grad\""},
      {"identify " + bad + " --mass 0.1 --com 0.1 --units counts", "counts per revolution"},
      {"identify " + bad + " --update-rig x.toml", "--update-rig FILE needs --experiment"},
      {"identify " + bad + " --mass 0.1 --com 0.1 --params x.toml", "add --experiment"},
      {"identify " + bad + " --mass 0.1 --com 0.1 --out x.toml", "needs --update-rig"},
      {"identify synth --J 0.01 --b 0 --mass 0.1", "needs --com"},
      {"identify synth --experiment elbow-locked", "--out FILE.csv is required"},
      {"identify synth --J -1 --b 0 --mass 0.1 --com 0.1 --out /tmp/x.csv",
       "must be finite and > 0"},
  };
  for (const Refusal& c : cases) {
    const Result r = RunCli(c.args);
    EXPECT_EQ(r.code, 2) << c.args;
    EXPECT_NE(r.err.find(c.message), std::string::npos) << c.args << "\nstderr: " << r.err;
  }
}

TEST(CliReproduce, IdentificationStageBesideThePaper) {
  const Result r = RunCliCached("reproduce --json");
  ASSERT_EQ(r.code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out)["stages"]["identification"];
  for (const char* e : {"elbow-locked", "bottom-locked"}) {
    const double J = j[e]["J"].get<double>(), Jp = j[e]["paper"]["J"].get<double>();
    const double b = j[e]["b"].get<double>(), bp = j[e]["paper"]["b"].get<double>();
    EXPECT_LT(std::abs(J / Jp - 1.0), 0.01) << e;
    EXPECT_LT(std::abs(b / bp - 1.0), 0.05) << e;
  }
  // the paper's J1 cannot come from the default geometry (I1 < 0): refused, said so
  EXPECT_TRUE(j["elbow-locked"]["rig_update"].contains("refused"));
  EXPECT_GT(j["bottom-locked"]["rig_update"]["inertia_kg_m2"].get<double>(), 0.0);
}

}  // namespace
}  // namespace cpdip

namespace cpdip {
namespace {

// cpdip scenario: the printed preset, run as a file, is the preset's run
TEST(CliScenario, APrintedPresetRunsAsThePreset) {
  for (const char* preset : {"fig3", "fig8"}) {
    const Result printed = RunCli(std::string("scenario --preset ") + preset);
    ASSERT_EQ(printed.code, 0) << printed.err;
    const auto path = WriteTemp(std::string("cpdip_printed_") + preset + ".toml", printed.out);
    const Result file = RunCli("simulate " + path.string() + " --json");
    const Result direct = RunCli(std::string("simulate --preset ") + preset + " --json");
    ASSERT_EQ(file.code, 0) << file.err;
    auto a = nlohmann::json::parse(file.out), b = nlohmann::json::parse(direct.out);
    a.erase("scenario");
    b.erase("scenario");
    EXPECT_EQ(a, b) << preset;
    const Result check = RunCli("scenario --check " + path.string());
    EXPECT_EQ(check.code, 0) << check.err;
    EXPECT_NE(check.out.find("a valid scenario"), std::string::npos) << check.out;
    std::filesystem::remove(path);
  }
}

TEST(CliScenario, CheckListsEveryProblemAndExitsTwo) {
  const auto path =
      WriteTemp("cpdip_check.toml", "duraton = 3\nsubsteps = 0\n[noise]\nvariance = [1, -1, 0]\n");
  const Result r = RunCli("scenario --check " + path.string());
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("3 problems in"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find(":1: unknown key \"duraton\": did you mean \"duration\"?"),
            std::string::npos)
      << r.err;
  EXPECT_NE(r.err.find(":2: substeps = 0"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find(":4: noise.variance"), std::string::npos) << r.err;
  std::filesystem::remove(path);
  EXPECT_EQ(RunCli("scenario --preset fig9").code, 2);
  EXPECT_EQ(RunCli("scenario --check /nonexistent.toml").code, 2);
}

// the issue's case: a period whose Nyquist frequency is the cart filter's
// cutoff killed `cpdip batch` with std::terminate; every bad scenario exits 2
TEST(CliBatch, ABadScenarioExitsTwoWithItsMessage) {
  const auto path = WriteTemp("cpdip_period.toml", "period = 0.01\n");
  for (const std::string cmd : {"batch ", "simulate "}) {
    const Result r = RunCli(cmd + path.string());
    EXPECT_EQ(r.code, 2) << cmd << r.err;
    EXPECT_NE(r.err.find("cutoff 50 Hz is at or above the Nyquist frequency 50 Hz"),
              std::string::npos)
        << cmd << r.err;
  }
  std::filesystem::remove(path);
}

TEST(CliSimulate, TheSupervisorsTripIsInTheJson) {
  const auto path = WriteTemp(
      "cpdip_trip.toml", "preset = \"fig6\"\nduration = 3\n[supervisor]\nangle_window_deg = 0.5\n");
  const Result r = RunCli("simulate " + path.string() + " --json");
  ASSERT_EQ(r.code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_TRUE(j["tripped"].get<bool>());
  EXPECT_EQ(j["trip_reason"].get<std::string>(), "angle_window");
  EXPECT_GE(j["trip_at_s"].get<double>(), 0.0);
  EXPECT_TRUE(j["fell"].get<bool>());  // 0 V from the trip on: the links fall
  const auto ok = nlohmann::json::parse(RunCli("simulate --preset fig6 --duration 1 --json").out);
  EXPECT_FALSE(ok["tripped"].get<bool>());
  EXPECT_TRUE(ok["trip_reason"].is_null());
  std::filesystem::remove(path);
}

// Fig 3 as the paper tests it: the sign of each coordinate's change after
// 50 ms, read again from the run's own trajectory.csv, and whether the links
// were caught (the run did not fall)
TEST(Cli, SimulateSaysTheFirstMovementAndWhetherTheLinksWereCaught) {
  const auto dir =
      std::filesystem::temp_directory_path() / ("cpdip_fig3_" + std::to_string(::getpid()));
  for (const bool ideal : {false, true}) {
    const Result r =
        RunCli("simulate --preset fig3 --json --out " + dir.string() + (ideal ? " --ideal" : ""));
    ASSERT_EQ(r.code, 0) << r.err;
    const auto j = nlohmann::json::parse(r.out);
    ASSERT_TRUE(j["first_movement"].is_object());
    const double at = j["first_movement"]["at_s"].get<double>();
    EXPECT_LE(at, 0.05 + 1e-12);
    EXPECT_EQ(j["caught"].get<bool>(), !j["fell"].get<bool>());
    std::ifstream csv(dir / "trajectory.csv");
    std::string line, header;
    std::getline(csv, header);
    std::vector<std::vector<double>> rows;
    while (std::getline(csv, line)) {
      std::vector<double> v;
      std::stringstream ss(line);
      std::string cell;
      while (std::getline(ss, cell, ',')) v.push_back(std::stod(cell));
      rows.push_back(v);
    }
    const auto k = static_cast<std::size_t>(std::lround(at / 1e-3));
    ASSERT_LT(k, rows.size());
    const double x0[3] = {0.0, -0.3, 0.5};  // the fig3 preset's start
    const char* names[3] = {"x", "th1", "th2"};
    for (int c = 0; c < 3; ++c) {
      const double d = rows[k][1 + c] - x0[c];
      EXPECT_EQ(j["first_movement"][names[c]].get<std::string>(), d > 0 ? "+" : "-")
          << names[c] << (ideal ? " (ideal)" : "");
    }
  }
  std::filesystem::remove_all(dir);
}

// the shipped rig files, under every command that takes a rig
TEST(Cli, EveryCommandTakesTheShippedRigFiles) {
  for (const char* rig : {"paper", "identified"}) {
    const std::string p = std::string(" --params ") + CPDIP_SOURCE_DIR + "/rigs/" + rig + ".toml";
    for (const std::string& cmd :
         {std::string("params --json"), std::string("linearize --json"),
          std::string("circuit --json"), std::string("lqr --json"),
          std::string("dynamics --state=0,0.1,0,0,0,0 --json"),
          std::string("simulate --preset fig6 --duration 0.5 --json"),
          std::string("batch --th1=0:0.05:2 --th2=0:0:1 --duration 0.5 --json"),
          std::string("run --plant sim --duration 0.2 --no-rt --json")}) {
      const Result r = RunCli(cmd + p);
      EXPECT_EQ(r.code, 0) << cmd << p << ": " << r.err;
      EXPECT_TRUE(nlohmann::json::accept(r.out)) << cmd << p;
    }
  }
  // the identified rig's geometry reaches the simulation: a different run
  const std::string base = "simulate --preset fig6 --duration 2 --json";
  const auto a = nlohmann::json::parse(RunCli(base).out);
  const auto b = nlohmann::json::parse(
      RunCli(base + " --params " + CPDIP_SOURCE_DIR + "/rigs/identified.toml").out);
  EXPECT_NE(a["ranges"]["th2_deg"], b["ranges"]["th2_deg"]);
}

// cpdip study drive: the contract of its JSON, and its verdict on a drive
// read again through `cpdip simulate` on a rig file with that drive
TEST(Cli, TheDriveStudysVerdictsAreWhatSimulateSaysOfThatDrive) {
  const Result r = RunCli("study drive --json");
  ASSERT_EQ(r.code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  ASSERT_EQ(j["rows"].size(), 100U);
  for (const auto& row : j["rows"]) {
    for (const char* k : {"speed_per_volt", "bandwidth_hz", "force_limit_n", "eq31_stable",
                          "fig3_first_movement", "fig3_caught", "fig6_ranges"}) {
      ASSERT_TRUE(row.contains(k)) << k;
    }
  }
  ASSERT_TRUE(j.contains("chosen"));
  // two rows, one caught and one not, through simulate on a rig file
  std::vector<nlohmann::json> picks;
  if (!j["chosen"].is_null()) picks.push_back(j["chosen"]);
  for (const auto& row : j["rows"]) {
    if (!row["fig3_caught"].get<bool>()) {
      picks.push_back(row);
      break;
    }
  }
  const double m = 1.095 + 0.096 + 0.12, c = 0.001;  // the built-in rig's moving mass, friction
  for (const auto& row : picks) {
    std::string rig = RunCli("params --plain").out;
    const auto set = [&](const std::string& key, const std::string& value) {
      const std::size_t at = rig.find("\n" + key + " = ");
      ASSERT_NE(at, std::string::npos) << key;
      const std::size_t end = rig.find('\n', at + 1);
      rig.replace(at, end - at, "\n" + key + " = " + value);
    };
    const double kv = 2.0 * std::numbers::pi * row["bandwidth_hz"].get<double>() * m - c;
    set("model", "'speed'");
    set("speed_per_volt", fmt::format("{:.17g}", row["speed_per_volt"].get<double>()));
    set("speed_loop_gain", fmt::format("{:.17g}", kv));
    set("force_limit", fmt::format("{:.17g}", row["force_limit_n"].get<double>()));
    const auto path = WriteTemp("cpdip_drive_rig.toml", rig);
    const Result sim =
        RunCli("simulate --preset fig3 --duration 2 --json --params " + path.string());
    ASSERT_EQ(sim.code, 0) << sim.err;
    const auto s = nlohmann::json::parse(sim.out);
    EXPECT_EQ(s["caught"].get<bool>(), row["fig3_caught"].get<bool>()) << row.dump();
    EXPECT_EQ(s["first_movement"]["x"], row["fig3_first_movement"]["x"]) << row.dump();
    EXPECT_EQ(s["first_movement"]["th2"], row["fig3_first_movement"]["th2"]) << row.dump();
  }
}

// cpdip study ranges: on the widths of a known drive's own Figs 6 and 7
// (the built-in rig with a 4 ms lag and 0.3 N of Coulomb friction on the
// rail, simulated by `cpdip simulate`), the fit from the built-in rig comes
// within 9% RMS of them (a cost of 0.05 over the six squared log-ratios: the
// search is local, the cost has many valleys, and the known drive's cost is
// 0, so this is the search's reach, not the widths' rounding); the best
// drive's widths are what `cpdip simulate` says of that drive on a rig file;
// the offset's command is -K1 x at Fig 6's printed centre (closed form);
// bad options exit 2 naming them.
TEST(Cli, TheRangeStudyReachesTheWidthsOfAKnownDrive) {
  std::string rig = RunCli("params --plain").out;
  const auto set = [&](std::string& text, const std::string& key, const std::string& value) {
    const std::size_t at = text.find("\n" + key + " = ");
    ASSERT_NE(at, std::string::npos) << key;
    const std::size_t end = text.find('\n', at + 1);
    text.replace(at, end - at, "\n" + key + " = " + value);
  };
  std::string truth = rig;
  set(truth, "lag_s", "0.004");
  set(truth, "coulomb_friction", "0.3");
  const auto truth_path = WriteTemp("cpdip_ranges_truth.toml", truth);
  const auto widths = [&](const std::string& preset, const std::string& params) {
    const Result sim = RunCli("simulate --preset " + preset + " --json --params " + params);
    EXPECT_EQ(sim.code, 0) << sim.err;
    const auto r = nlohmann::json::parse(sim.out)["ranges"];
    std::vector<double> w;
    for (const char* ch : {"x_mm", "th1_deg", "th2_deg"})
      w.push_back(r[ch][1].get<double>() - r[ch][0].get<double>());
    return w;
  };
  const std::vector<double> w6 = widths("fig6", truth_path.string());
  const std::vector<double> w7 = widths("fig7", truth_path.string());
  const Result r = RunCli(
      fmt::format("study ranges --modes force --max-delay 0 --figures 6,7 --evaluations 200 --json "
                  "--widths {:.17g},{:.17g},{:.17g} --fig7-widths {:.17g},{:.17g},{:.17g}",
                  w6[0], w6[1], w6[2], w7[0], w7[1], w7[2]));
  ASSERT_EQ(r.code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  ASSERT_EQ(j["fits"].size(), 4U);  // four starts at one dead time
  const auto& best = j["best"]["force"];
  EXPECT_LE(best["cost"].get<double>(), 0.05) << best.dump(1);
  for (const char* k : {"mode", "delay_s", "keys", "cost", "terms", "widths", "ranges", "fell"}) {
    EXPECT_TRUE(best.contains(k)) << k;
  }
  // the best drive through simulate on a rig file
  std::string fitted = rig;
  const auto& keys = best["keys"];
  set(fitted, "newton_per_volt",
      fmt::format("{:.17g}", keys["actuator.newton_per_volt"].get<double>()));
  set(fitted, "lag_s", fmt::format("{:.17g}", keys["actuator.lag_s"].get<double>()));
  set(fitted, "coulomb_friction",
      fmt::format("{:.17g}", keys["cart.coulomb_friction"].get<double>()));
  set(fitted, "friction", fmt::format("{:.17g}", keys["cart.friction"].get<double>()));
  const auto fitted_path = WriteTemp("cpdip_ranges_fitted.toml", fitted);
  const std::vector<double> again = widths("fig6", fitted_path.string());
  for (int c = 0; c < 3; ++c) {
    // (the JSON's and simulate's to their printed digits)
    EXPECT_NEAR(again[c], best["widths"]["fig6"][c].get<double>(), 1e-9 * (1.0 + again[c])) << c;
  }
  // -K1 x at -71.5 mm, K1 = 31.6228 (eq 31)
  EXPECT_NEAR(j["offset"]["steady_command_v"].get<double>(), 31.6228 * 0.0715, 1e-4);
  for (const auto& [args, want] : std::vector<std::pair<std::string, std::string>>{
           {"--modes fast", "\"fast\" is not a drive mode"},
           {"--widths 1,2", "--widths"},
           {"--widths 1,0,2", "three widths above 0"},
           {"--figures 3,6", "6 and 7 are the fit's"},
           {"--figures 6,7,9", "9 is not one of"},
           {"--max-delay -1", "--max-delay -1"},
           {"--evaluations 0", "--evaluations 0"}}) {
    const Result bad = RunCli("study ranges " + args);
    EXPECT_EQ(bad.code, 2) << args;
    EXPECT_NE(bad.err.find(want), std::string::npos) << args << ": " << bad.err;
  }
}

}  // namespace
}  // namespace cpdip

// What a newcomer meets at the command line: the printed assumptions say
// what ran (the drive of the rig given, the batch's own switch-on), a rig
// file given as a scenario (or the reverse) is named as such, and a run
// against a plant that never answered does not exit 0.
namespace cpdip {
namespace {

TEST(CliNewcomer, TheAssumptionsNameTheDriveThatRan) {
  const std::string rig_file = std::string(CPDIP_SOURCE_DIR) + "/rigs/swingup.toml";
  const Rig rig = LoadRigFile(rig_file);  // the drive as the rig file gives it
  ASSERT_NE(rig.actuator.newton_per_volt, 1.0);
  const std::string expected =
      fmt::format("actuator: force mode, {:g} N per V", rig.actuator.newton_per_volt);
  const Result r = RunCli("simulate --preset fig6 --duration 0.2 --json --params " + rig_file);
  ASSERT_EQ(r.code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  bool named = false;
  for (const auto& a : j["assumptions"]) {
    const std::string s = a.get<std::string>();
    EXPECT_EQ(s.find("1 N per V"), std::string::npos) << s;
    named = named || s.starts_with(expected);
  }
  EXPECT_TRUE(named) << j["assumptions"].dump();
  // the built-in rig's own words stay the paper's
  const auto plain =
      nlohmann::json::parse(RunCli("simulate --preset fig6 --duration 0.2 --json").out);
  EXPECT_NE(plain["assumptions"].dump().find("force mode, 1 N per V, +-10 V"), std::string::npos);
}

TEST(CliNewcomer, ABatchsAssumptionsSayEachRunsSwitchOnAndGain) {
  const Result r = RunCli(
      "batch --preset fig6 --th1 0.1:0.1:1 --th2=-0.05:0:2 --duration 0.2 --json "
      "--gains='31.6228,-152.2980,-363.5368,28.6113,-40.1372,-25.3043;"
      "31.6228,-154.0841,-364.6620,51.1444,-35.3161,-40.3124'");
  ASSERT_EQ(r.code, 0) << r.err;
  const auto runs = nlohmann::json::parse(r.out)["runs"];
  ASSERT_EQ(runs.size(), 4u);
  for (const auto& run : runs) {
    const std::string a = run["assumptions"].dump();
    EXPECT_EQ(a.find("th1 = 0.02"), std::string::npos) << a;  // the preset's, not the run's
    EXPECT_NE(a.find(fmt::format("switch-on at th1 = {}, th2 = {} rad",
                                 FormatNumber(run["th1_0"].get<double>()),
                                 FormatNumber(run["th2_0"].get<double>()))),
              std::string::npos)
        << a;
    EXPECT_NE(a.find(fmt::format("gain: K#{} of --gains", run["gain_index"].get<int>())),
              std::string::npos)
        << a;
  }
  // each run's gain is its own, not the scenario's
  EXPECT_EQ(runs[3]["gain"][3].get<double>(), 51.1444);
  EXPECT_EQ(runs[0]["gain"][3].get<double>(), 28.6113);
}

TEST(CliNewcomer, AFileOfTheOtherKindIsNamedOnce) {
  const std::string rig_file = std::string(CPDIP_SOURCE_DIR) + "/rigs/paper.toml";
  const Result as_scenario = RunCli("simulate " + rig_file);
  EXPECT_EQ(as_scenario.code, 2);
  EXPECT_NE(as_scenario.err.find("this looks like a rig file"), std::string::npos)
      << as_scenario.err;
  EXPECT_NE(as_scenario.err.find("--params"), std::string::npos) << as_scenario.err;
  EXPECT_EQ(std::count(as_scenario.err.begin(), as_scenario.err.end(), '\n'), 1)
      << as_scenario.err;  // one line, not one per section
  const auto dir = std::filesystem::temp_directory_path() / "cpdip_newcomer";
  std::filesystem::create_directories(dir);
  const auto scenario = dir / "scenario.toml";
  std::ofstream(scenario) << "preset = \"fig6\"\nduration = 2.0\n[noise]\nvariance = [0, 0, 0]\n";
  const Result as_rig = RunCli("simulate --preset fig6 --params " + scenario.string());
  EXPECT_EQ(as_rig.code, 2);
  EXPECT_NE(as_rig.err.find("this looks like a scenario file"), std::string::npos) << as_rig.err;
  EXPECT_EQ(std::count(as_rig.err.begin(), as_rig.err.end(), '\n'), 1) << as_rig.err;
  std::filesystem::remove_all(dir);
}

// nothing listens on loopback's UDP port 1: not one measurement comes back
TEST(CliNewcomer, ARunWhosePlantNeverAnsweredExitsSeven) {
  const Result r = RunCli("run --plant udp://127.0.0.1:1 --duration 0.3 --no-rt --json");
  ASSERT_EQ(r.code, 7) << r.out << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_FALSE(j["plant_answered"].get<bool>());
  EXPECT_EQ(j["packets"]["received"].get<int>(), 0);
  const Result text = RunCli("run --plant udp://127.0.0.1:1 --duration 0.3 --no-rt");
  EXPECT_EQ(text.code, 7);
  EXPECT_NE(text.out.find("the plant never answered"), std::string::npos) << text.out;
  // the simulated rig always answers
  const Result sim = RunCli("run --preset fig6 --duration 0.3 --no-rt --json");
  ASSERT_EQ(sim.code, 0) << sim.err;
  EXPECT_TRUE(nlohmann::json::parse(sim.out)["plant_answered"].get<bool>());
}

TEST(CliNewcomer, ASimulatedSwingUpPrintsNoFirstMovement) {
  const Result r = RunCli("simulate --preset swingup --duration 0.2");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(r.out.find("first movement"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("swing-up:"), std::string::npos) << r.out;
  const Result fig3 = RunCli("simulate --preset fig3");
  EXPECT_NE(fig3.out.find("first movement"), std::string::npos) << fig3.out;
}

}  // namespace
}  // namespace cpdip
