find_package(GTest REQUIRED)
include(GoogleTest)

add_executable(cpdip_tests
  test_rig.cpp
  test_model.cpp
  test_cli.cpp
  test_brayton_moser.cpp
  test_circuit.cpp
  test_lqr.cpp
  test_sim.cpp
  test_excitation.cpp
  test_log_fit.cpp
  test_loop.cpp
  test_scenario.cpp
  test_ident.cpp
  test_design.cpp
  test_paper.cpp
  test_report.cpp
  test_reach.cpp
  test_swingup.cpp
  test_kalman.cpp
  test_estimator.cpp
  test_tuning.cpp
  test_serial.cpp
  test_blake2s.cpp
)
# (util: openpty, for the serial line's tests on pseudo-terminals; OpenSSL's
# libcrypto: the outside reference of the firmware's BLAKE2s)
find_package(OpenSSL 3 REQUIRED COMPONENTS Crypto)
target_link_libraries(cpdip_tests PRIVATE cpdip::cpdip GTest::gtest_main fmt::fmt
                      nlohmann_json::nlohmann_json cpdip_warnings util OpenSSL::Crypto)
target_compile_definitions(cpdip_tests PRIVATE
  CPDIP_CLI_PATH="$<TARGET_FILE:cpdip_cli>"
  CPDIP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
# (the tests run the program at CPDIP_CLI_PATH, which `all` builds; no
# add_dependencies on it, so that their compiling need not wait for its link)
if(CPDIP_PCH AND NOT CPDIP_UNITY)
  target_precompile_headers(cpdip_tests PRIVATE <gtest/gtest.h> <nlohmann/json.hpp> <fmt/format.h>
                            <Eigen/Core> <Eigen/Dense> <string> <vector>)
endif()
if(CPDIP_UNITY)
  set_target_properties(cpdip_tests PROPERTIES UNITY_BUILD ON UNITY_BUILD_BATCH_SIZE 4)
endif()
gtest_discover_tests(cpdip_tests DISCOVERY_TIMEOUT 60)

# the real-time runtime: unit tests and the loopback fault tests, one at a
# time (two real-time loops must not share a core); label `wallclock`, the
# tests scripts/stress.sh repeats on a loaded machine (TIMEOUT only guards
# against a hang: each test bounds its own waits)
# (test_lockstep.cpp: the serial and the UDP loop stepped by the test, on
# the firmware's host port directly: its headers)
add_executable(cpdip_runtime_tests test_runtime.cpp test_lockstep.cpp)
target_link_libraries(cpdip_runtime_tests PRIVATE cpdip::cpdip cpdip_docs GTest::gtest_main fmt::fmt
                      nlohmann_json::nlohmann_json cpdip_warnings util)
target_include_directories(cpdip_runtime_tests PRIVATE ${PROJECT_SOURCE_DIR}/firmware/ports/host)
if(CPDIP_SANITIZE)
  # (the 30 s serial line at 1% damage runs in Release only)
  target_compile_definitions(cpdip_runtime_tests PRIVATE CPDIP_SANITIZED=1)
endif()
target_compile_definitions(cpdip_runtime_tests PRIVATE CPDIP_CLI_PATH="$<TARGET_FILE:cpdip_cli>"
  CPDIP_SOURCE_DIR="${PROJECT_SOURCE_DIR}" CPDIP_VERSION="${PROJECT_VERSION}")
gtest_discover_tests(cpdip_runtime_tests DISCOVERY_TIMEOUT 60
                     PROPERTIES RESOURCE_LOCK realtime TIMEOUT 300 LABELS wallclock)

# the batch's SIMD lanes on each instruction set this CPU has: the lockstep
# run against the run alone, bit for bit, with the process capped at AVX2 and
# at SSE2 (CPDIP_SIMD; the default run above takes the CPU's best)
foreach(level avx2 sse2)
  add_test(NAME simd.${level}.LockstepBatchEqualsSingleRuns
           COMMAND cpdip_tests --gtest_filter=Simulator.Lockstep*:Simulator.ShiftedTrig*:Basin.Plane*)
  set_tests_properties(simd.${level}.LockstepBatchEqualsSingleRuns PROPERTIES
                       ENVIRONMENT CPDIP_SIMD=${level} TIMEOUT 300)
endforeach()
