// `cpdip pil` as a user runs it (docs/codegen.md, "Processor in the loop"):
// the generated controller on the emulated board with the simulated rig in
// the loop. What each run is held to comes from outside the target: the
// same C compiled for this host (a second compiler's build, bit for bit),
// the C++ controller (a second formulation: double bit for bit, float within
// the a-priori bound of codegen/float_bound.hpp), the simulator's fall
// verdict.

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

#include "../unit/cli_run.hpp"

namespace cpdip {
namespace {

namespace fs = std::filesystem;
using testing::RunCli;
using testing::Slurp;

fs::path TempDir(const std::string& name) {
  const fs::path d =
      fs::temp_directory_path() / ("cpdip_pil_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

bool HaveTools() {
  return std::system(
             "command -v qemu-system-arm >/dev/null && command -v arm-none-eabi-gcc "
             ">/dev/null && command -v cc >/dev/null") == 0;
}

// every period the target answered equal to both references, no mismatch,
// the run balanced, and the target's figures present
void ExpectAllEqual(const nlohmann::json& j, long periods) {
  EXPECT_EQ(j["periods"].get<long>(), periods);
  EXPECT_EQ(j["equal_host"].get<long>(), periods);
  EXPECT_EQ(j["equal_cpp"].get<long>(), periods);
  EXPECT_TRUE(j["first_mismatch"].is_null()) << j["first_mismatch"];
  EXPECT_TRUE(j["balanced"].get<bool>()) << j.dump();
  const double mean = j["instructions_per_period"]["mean"].get<double>();
  const double max = j["instructions_per_period"]["max"].get<double>();
  EXPECT_GT(mean, 0.0);
  EXPECT_GE(max, mean);
  EXPECT_GT(j["stack_bytes"].get<long>(), 0);
  EXPECT_LT(j["stack_bytes"].get<long>(), j["stack_painted_bytes"].get<long>());
}

// Fig 6's float controller on the Cortex-M4F: 3 s (3000 periods) with the
// rig's noise and quantisation, every command the host build's bit for bit
// and within the float bound of the C++ double controller; its trajectory
// written as simulate writes one
TEST(Pil, Fig6FloatOnTheCortexM4FIsTheHostBuildAndWithinTheBound) {
  if (!HaveTools()) GTEST_SKIP() << "no qemu-system-arm or arm-none-eabi-gcc";
  const fs::path d = TempDir("fig6");
  const auto r = RunCli("pil --preset fig6 --duration 3 --json --out " + d.string());
  ASSERT_EQ(r.code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["board"], "mps2-an386");
  EXPECT_EQ(j["precision"], "float");
  ExpectAllEqual(j, 3000);
  std::ifstream csv(d / "trajectory.csv");
  std::string header, line;
  std::getline(csv, header);
  long rows = 0;
  while (std::getline(csv, line)) rows += line.empty() ? 0 : 1;
  EXPECT_EQ(header.rfind("t,x,th1,th2", 0), 0u) << header;
  EXPECT_EQ(rows, 3000);
  fs::remove_all(d);
}

// Fig 8's float controller on the Cortex-M4F: 2 s of its run, every command
// equal as fig6's above. (Not under the sanitizers: fig6's host path with
// another scenario.)
TEST(Pil, Fig8FloatOnTheCortexM4FIsTheHostBuildAndWithinTheBound) {
  if (!HaveTools()) GTEST_SKIP() << "no qemu-system-arm or arm-none-eabi-gcc";
#ifdef CPDIP_SANITIZED
  GTEST_SKIP() << "fig6's path again with another scenario";
#endif
  const auto r = RunCli("pil --preset fig8 --duration 2 --json");
  ASSERT_EQ(r.code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["precision"], "float");
  ExpectAllEqual(j, 2000);
}

// The double controller on the Cortex-M7 with its double-precision FPU: bit
// for bit the C++ controller in the loop
TEST(Pil, DoubleOnTheCortexM7IsTheCppBitForBit) {
  if (!HaveTools()) GTEST_SKIP() << "no qemu-system-arm or arm-none-eabi-gcc";
  const auto r =
      RunCli("pil --preset fig6 --precision double --board mps2-an500 --duration 2 --json");
  ASSERT_EQ(r.code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["board"], "mps2-an500");
  EXPECT_EQ(j["precision"], "double");
  ExpectAllEqual(j, 2000);
}

// The swing-up's controller, its plan and gains as tables in the image's
// flash: 6 s from hanging, the plan's 5 s then a second upright, caught on
// the target as on the host, every command equal as above. (Not under the
// sanitizers: the same host path as fig6's, with an IPOPT plan first.)
TEST(Pil, TheSwingUpIsCaughtOnTheTarget) {
  if (!HaveTools()) GTEST_SKIP() << "no qemu-system-arm or arm-none-eabi-gcc";
#ifdef CPDIP_SANITIZED
  GTEST_SKIP() << "fig6's path again, with a plan made first (about a minute under ASan)";
#endif
  const auto r = RunCli("pil --preset swingup --duration 6 --json");
  ASSERT_EQ(r.code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_TRUE(j["caught"].get<bool>()) << j.dump();
  EXPECT_TRUE(j["balanced"].get<bool>()) << j.dump();
  EXPECT_EQ(j["periods"].get<long>(), 6000);
  EXPECT_EQ(j["equal_host"].get<long>(), 6000);
  EXPECT_TRUE(j["first_mismatch"].is_null()) << j["first_mismatch"];
  // the preset's estimator is the Kalman filter from the catch on, which has
  // no a-priori float bound (docs/codegen.md): not compared with the C++
  EXPECT_TRUE(j["equal_cpp"].is_null()) << j["equal_cpp"];
  EXPECT_GT(j["instructions_per_period"]["max"].get<double>(),
            j["instructions_per_period"]["mean"].get<double>());
}

// Fused multiply-adds on the target (the generated code is written without
// them): the host build's bits no longer hold, and the run exits 1 naming the
// first period and both values
TEST(Pil, AFusedMultiplyAddOnTheTargetIsAMismatchNamedByItsPeriod) {
  if (!HaveTools()) GTEST_SKIP() << "no qemu-system-arm or arm-none-eabi-gcc";
  const auto r = RunCli("pil --preset fig6 --duration 1 --json --target-cflags=-ffp-contract=fast");
  EXPECT_EQ(r.code, 1) << r.err;
  EXPECT_NE(r.err.find("period "), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("the host build's"), std::string::npos) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  ASSERT_FALSE(j["first_mismatch"].is_null());
  EXPECT_EQ(j["first_mismatch"]["against"], "host");
  EXPECT_LT(j["equal_host"].get<long>(), j["periods"].get<long>());
}

TEST(Pil, BadInputExitsTwoNamingIt) {
  const fs::path d = TempDir("bad");
  { std::ofstream(d / "ideal.toml") << "preset = 'fig6'\nideal = true\n"; }
  const struct {
    std::string args, env, says;
  } cases[] = {
      {"pil --preset fig6 --board mps2-an505", "", "mps2-an505"},
      {"pil " + (d / "ideal.toml").string(), "", "ideal"},
      {"pil --preset fig6 --duration -1", "", "--duration"},
      {"pil --preset fig9", "", "fig9"},
      {"pil --preset fig6 --duration 1", "CPDIP_ARM_GCC=/nonexistent/arm-none-eabi-gcc",
       "gcc-arm-none-eabi"},
      {"pil --preset fig6 --duration 1", "CPDIP_QEMU_ARM=/nonexistent/qemu-system-arm",
       "apt-get install qemu-system-arm"},
  };
  for (const auto& c : cases) {
    const auto r = RunCli(c.args, c.env);
    EXPECT_EQ(r.code, 2) << c.args << "\n" << r.err;
    EXPECT_NE(r.err.find(c.says), std::string::npos) << c.args << ": " << r.err;
    EXPECT_TRUE(r.out.empty()) << c.args;
  }
  fs::remove_all(d);
}

}  // namespace
}  // namespace cpdip
