# the version header, regenerated at every build (cheap: git describe)
set(CPDIP_VERSION_HEADER ${CMAKE_CURRENT_BINARY_DIR}/generated/cpdip_version.hpp)
add_custom_target(cpdip_version
  COMMAND ${CMAKE_COMMAND} -DSRC=${PROJECT_SOURCE_DIR} -DOUT=${CPDIP_VERSION_HEADER}
          -DVERSION=${PROJECT_VERSION} -P ${PROJECT_SOURCE_DIR}/cmake/version.cmake
  BYPRODUCTS ${CPDIP_VERSION_HEADER}
  COMMENT "cpdip_version.hpp from git describe")

# the sources `cpdip pil` builds its target image and its host library from
# (firmware/: docs/codegen.md), embedded as the report's assets are
# (cmake/embed.cmake, when CMake configures), so that the program needs no
# source tree at run time
set(fw ${PROJECT_SOURCE_DIR}/firmware)
set(cpdip_pil_files
  "error_h=${fw}/include/cpdip_fw/error.h" "framing_h=${fw}/include/cpdip_fw/framing.h"
  "pil_h=${fw}/include/cpdip_fw/pil.h" "protocol_h=${fw}/include/cpdip_fw/protocol.h"
  "hal_h=${fw}/include/cpdip_fw/hal.h" "plant_h=${fw}/include/cpdip_fw/plant.h"
  "bytes_h=${fw}/src/bytes.h" "protocol_c=${fw}/src/protocol.c" "framing_c=${fw}/src/framing.c"
  "pil_c=${fw}/src/pil.c" "uart_h=${fw}/ports/cortex-m/uart.h" "uart_c=${fw}/ports/cortex-m/uart.c"
  "startup_c=${fw}/ports/cortex-m/startup.c" "pil_main_c=${fw}/ports/cortex-m/pil_main.c"
  "systick_h=${fw}/ports/cortex-m/systick.h" "mps2_ld=${fw}/ports/cortex-m/mps2_an386.ld"
  "pil_shim_c=${fw}/ports/host/pil_shim.c")
set(cpdip_pil_assets "")
set(cpdip_pil_depends "")
foreach(pair IN LISTS cpdip_pil_files)
  string(APPEND cpdip_pil_assets "${pair}|")
  string(FIND "${pair}" "=" eq)
  math(EXPR from "${eq} + 1")
  string(SUBSTRING "${pair}" ${from} -1 path)
  list(APPEND cpdip_pil_depends ${path})
endforeach()
string(REGEX REPLACE "\\|$" "" cpdip_pil_assets "${cpdip_pil_assets}")
set(CPDIP_PIL_SOURCES_CPP ${CMAKE_CURRENT_BINARY_DIR}/generated/pil_sources.cpp)
execute_process(COMMAND ${CMAKE_COMMAND} "-DASSETS=${cpdip_pil_assets}" -DNAMESPACE=cpdip::cli
                        -DFUNCTION=PilSource -DOUT=${CPDIP_PIL_SOURCES_CPP}
                        -P ${PROJECT_SOURCE_DIR}/cmake/embed.cmake
                RESULT_VARIABLE cpdip_embed_pil_result)
if(NOT cpdip_embed_pil_result EQUAL 0)
  message(FATAL_ERROR "cmake/embed.cmake could not write ${CPDIP_PIL_SOURCES_CPP}")
endif()
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${cpdip_pil_depends})

add_executable(cpdip_cli
  ${CPDIP_PIL_SOURCES_CPP}
  cmd_report.cpp
  cmd_plot.cpp
  plot.cpp
  tools.cpp
  pil.cpp
  cmd_pil.cpp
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
target_link_libraries(cpdip_cli PRIVATE cpdip::cpdip cpdip_docs cpdip::live CLI11::CLI11 fmt::fmt nlohmann_json::nlohmann_json ${CMAKE_DL_LIBS}
                      cpdip_warnings)
# Open MPI (Debian's libopenmpi-dev, found by the top CMakeLists): roa,
# montecarlo and tune split over ranks; without it they run on one machine
if(MPI_CXX_FOUND)
  target_link_libraries(cpdip_cli PRIVATE cpdip_mpi)  # (CPDIP_HAVE_MPI with it)
endif()
install(TARGETS cpdip_cli RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
