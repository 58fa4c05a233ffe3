# the version header, regenerated at every build (cheap: git describe)
set(CPDIP_VERSION_HEADER ${CMAKE_CURRENT_BINARY_DIR}/generated/cpdip_version.hpp)
add_custom_target(cpdip_version
  COMMAND ${CMAKE_COMMAND} -DSRC=${PROJECT_SOURCE_DIR} -DOUT=${CPDIP_VERSION_HEADER}
          -DVERSION=${PROJECT_VERSION} -P ${PROJECT_SOURCE_DIR}/cmake/version.cmake
  BYPRODUCTS ${CPDIP_VERSION_HEADER}
  COMMENT "cpdip_version.hpp from git describe")

add_executable(cpdip_cli
  cmd_report.cpp
  cmd_plot.cpp
  plot.cpp
  live_view.cpp
  cmd_study.cpp
  cmd_reach.cpp
  cluster.cpp
  main.cpp
  version.cpp
  cli_util.cpp
  cmd_model.cpp
  cmd_reproduce.cpp
  cmd_circuit.cpp
  cmd_lqr.cpp
  cmd_simulate.cpp
  cmd_identify.cpp
  cmd_run.cpp
  cmd_log.cpp
  cmd_swingup.cpp
  cmd_codegen.cpp
  cmd_kalman.cpp
  cmd_excite.cpp
  cmd_param.cpp
)
add_dependencies(cpdip_cli cpdip_version)
# (a unity build parses those headers once per batch: a precompiled header
# would add a step before the batches and save little)
if(CPDIP_PCH AND NOT CPDIP_UNITY)
  target_precompile_headers(cpdip_cli PRIVATE <CLI/CLI.hpp> <nlohmann/json.hpp> <fmt/format.h>
                            <Eigen/Core> <string> <vector>)
endif()
set_target_properties(cpdip_cli PROPERTIES OUTPUT_NAME cpdip)
if(CPDIP_UNITY)
  set_target_properties(cpdip_cli PROPERTIES UNITY_BUILD ON UNITY_BUILD_BATCH_SIZE 12)
endif()
# The program's own code is option parsing, tables and JSON around the
# library's calls, and none of it is a hot path (the loops, the simulations and
# the numerics are the library's, compiled at the build type's -O3; the
# benchmarks run those). A Release build compiles it at -O1: its unity batches
# in about two thirds of -O3's time (GCC 12: 44 s against 67 s for one), the
# README's first command's wait for its first result.
if(CMAKE_BUILD_TYPE STREQUAL "Release")
  target_compile_options(cpdip_cli PRIVATE -O1)
endif()
target_include_directories(cpdip_cli PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)
target_link_libraries(cpdip_cli PRIVATE cpdip::cpdip cpdip_docs cpdip::live CLI11::CLI11 fmt::fmt nlohmann_json::nlohmann_json
                      cpdip_warnings)
# Open MPI (Debian's libopenmpi-dev, found by the top CMakeLists): roa,
# montecarlo and tune split over ranks; without it they run on one machine
if(MPI_CXX_FOUND)
  target_link_libraries(cpdip_cli PRIVATE cpdip_mpi)  # (CPDIP_HAVE_MPI with it)
endif()
install(TARGETS cpdip_cli RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
