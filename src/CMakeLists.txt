# the live view's server (Boost.Beast), a library of its own: what links the
# core library (the fuzz targets, an outside project) does not compile Beast.
# Defined first: its one file is the longest job of the build (a minute), and
# Ninja starts ready jobs in the order they are defined, so it runs beside
# the library's files rather than alone at the end.
if(NOT CPDIP_FUZZ)
  add_library(cpdip_live live/server.cpp live/client.cpp)
  add_library(cpdip::live ALIAS cpdip_live)
  set_target_properties(cpdip_live PROPERTIES EXPORT_NAME live POSITION_INDEPENDENT_CODE ON)
  target_link_libraries(cpdip_live
    PUBLIC cpdip
    PRIVATE fmt::fmt Boost::headers Threads::Threads $<BUILD_INTERFACE:cpdip_warnings>
            $<BUILD_INTERFACE:nlohmann_json::nlohmann_json>)
endif()

# the generated controller's fixed C (codegen/fixed.c), embedded as the
# report's assets are (cmake/embed.cmake, when CMake configures) for the
# generator to copy in
set(CPDIP_CODEGEN_FIXED_CPP ${CMAKE_CURRENT_BINARY_DIR}/generated/codegen_fixed.cpp)
execute_process(COMMAND ${CMAKE_COMMAND}
                        "-DASSETS=fixed_c=${CMAKE_CURRENT_SOURCE_DIR}/codegen/fixed.c"
                        -DNAMESPACE=cpdip::codegen::detail -DFUNCTION=EmbeddedSource
                        -DOUT=${CPDIP_CODEGEN_FIXED_CPP} -P ${PROJECT_SOURCE_DIR}/cmake/embed.cmake
                RESULT_VARIABLE cpdip_embed_fixed_result)
if(NOT cpdip_embed_fixed_result EQUAL 0)
  message(FATAL_ERROR "cmake/embed.cmake could not write ${CPDIP_CODEGEN_FIXED_CPP}")
endif()
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS
             ${CMAKE_CURRENT_SOURCE_DIR}/codegen/fixed.c ${PROJECT_SOURCE_DIR}/cmake/embed.cmake)

add_library(cpdip
  core/error.cpp
  core/schema.cpp
  numerics/linear_response.cpp
  numerics/riccati.cpp
  numerics/spectral.cpp
  model/rig.cpp
  model/euler_lagrange.cpp
  model/brayton_moser.cpp
  model/circuit.cpp
  control/lqr.cpp
  control/analysis.cpp
  control/controller.cpp
  control/excitation.cpp
  control/design.cpp
  control/kalman.cpp
  control/loop_analysis.cpp
  loop/tuning.cpp
  plant/sensors.cpp
  plant/simulated_plant.cpp
  plant/lanes.cpp
  plant/lanes_sse2.cpp
  plant/lanes_avx2.cpp
  plant/lanes_avx512.cpp
  plant/derivatives.cpp
  numerics/sincos.cpp
  loop/supervisor.cpp
  loop/recorder.cpp
  sim/simulator.cpp
  runtime/protocol.cpp
  runtime/log.cpp
  runtime/realtime.cpp
  runtime/udp.cpp
  runtime/protocol_plant.cpp
  runtime/serial.cpp
  runtime/runner.cpp
  runtime/tuner.cpp
  runtime/planner_thread.cpp
  runtime/plant_server.cpp
  runtime/plant_faults.cpp
  paper/presets.cpp
  ident/pendulum_fit.cpp
  ident/log_fit.cpp
  ident/rig_update.cpp
  io/toml_input.cpp
  io/schema.cpp
  io/rig_file.cpp
  io/scenario_schema.cpp
  io/scenario_read.cpp
  io/scenario_resolve.cpp
  io/scenario_print.cpp
  io/swing_file.cpp
  io/trajectory_file.cpp
  io/plan_file.cpp
  io/mat_file.cpp
  io/csv_table.cpp
  io/decimate.cpp
  reach/basin.cpp
  reach/montecarlo.cpp
  reach/tune.cpp
  reach/robustness.cpp
  codegen/controller.cpp
  codegen/float_bound.cpp
  codegen/parts.cpp
  codegen/fixed.cpp
  ${CPDIP_CODEGEN_FIXED_CPP}
  # the rig's side of the protocol, in C99 (firmware/): the one codec and
  # plant-side logic and its period, over the host port for `plant serve`
  ../firmware/src/protocol.c
  ../firmware/src/plant.c
  ../firmware/src/serve.c
  ../firmware/src/framing.c
  ../firmware/src/hal.c
  ../firmware/src/pil.c
  ../firmware/src/blake2s.c
  ../firmware/ports/host/udp.c
  ../firmware/ports/host/serial.c
  swingup/collocation.cpp
  swingup/problem.cpp
  swingup/plan.cpp
  swingup/ipopt_adapter.cpp
  swingup/ipopt_status.cpp
  swingup/sample.cpp
  swingup/tracking.cpp
  swingup/setup.cpp
  swingup/replan.cpp
  swingup/catch.cpp
)
add_library(cpdip::cpdip ALIAS cpdip)
# The batch's SIMD lanes: each kernel compiled for its instructions alone and
# called only on a CPU that has them (numerics/sincos.cpp picks); no fused
# multiply-add anywhere in them, so that a lane computes what the scalar
# model computes, bit for bit (plant/lanes.hpp)
set_source_files_properties(plant/lanes_sse2.cpp PROPERTIES COMPILE_OPTIONS "-ffp-contract=off")
set_source_files_properties(plant/lanes_avx2.cpp PROPERTIES
  COMPILE_OPTIONS "-mavx2;-mfma;-ffp-contract=off")
set_source_files_properties(plant/lanes_avx512.cpp PROPERTIES
  COMPILE_OPTIONS "-mavx512f;-mavx2;-mfma;-ffp-contract=off")
if(CPDIP_SANITIZE)
  # the sanitizer build's -O1 (scripts/test.sh) is clang's slowest case for
  # the AVX-512 kernels: 130 s to compile (26 s at -O2) and xsimd's calls
  # left out of line; -O2 there, still instrumented. And UBSan's
  # pointer-overflow check, on every load and store of the registers' arrays,
  # keeps clang from holding them in registers: a range study's batches ran
  # 60 s instead of 14 s, 85% of it in the kernel. The kernels index fixed
  # arrays at constant offsets; ASan still checks each access and the rest
  # of UBSan each operation
  set_property(SOURCE plant/lanes_sse2.cpp plant/lanes_avx2.cpp plant/lanes_avx512.cpp
               APPEND PROPERTY COMPILE_OPTIONS "-O2;-fno-sanitize=pointer-overflow")
  # The automatic derivatives (Ceres' Jets in the log fit, Eigen's
  # AutoDiffScalar in the swing-up's collocation and tracking) are Eigen
  # expressions over small fixed vectors, left out of line at -O1: each
  # temporary on the stack got ASan's red zones and each address UBSan's
  # pointer-overflow check. Without those two (heap and global accesses still
  # checked by ASan, every operation by the rest of UBSan) two LogFit tests
  # ran 25 s instead of 45 s and the scenario's swing-up section 37 s instead
  # of 48 s
  set_property(SOURCE ident/log_fit.cpp swingup/collocation.cpp swingup/tracking.cpp
               APPEND PROPERTY COMPILE_OPTIONS "-fno-sanitize=pointer-overflow;-mllvm;-asan-stack=0")
endif()
# xsimd's headers only: Debian's xsimd target also asks for xtl, which the
# kernels do not use
get_target_property(CPDIP_XSIMD_INCLUDE xsimd INTERFACE_INCLUDE_DIRECTORIES)
target_include_directories(cpdip PRIVATE ${CPDIP_SLEEF_INCLUDE_DIR} ${CPDIP_XSIMD_INCLUDE}
                           ${CPDIP_MATIO_INCLUDE_DIR})
# IPOPT's headers as system headers (they do not compile warning-free), in the
# planner's adapter alone
set_source_files_properties(swingup/ipopt_adapter.cpp swingup/ipopt_status.cpp PROPERTIES
  COMPILE_DEFINITIONS HAVE_CSTDDEF COMPILE_OPTIONS "-isystem;${CPDIP_IPOPT_INCLUDE_DIR}")
if(CPDIP_PCH)
  target_precompile_headers(cpdip PRIVATE <Eigen/Core> <Eigen/Dense> <fmt/format.h> <string>
                            <vector> <optional> <functional>)
  # the SIMD kernels are compiled with their own instruction sets: a header
  # precompiled without them would not match
  set_source_files_properties(plant/lanes_sse2.cpp plant/lanes_avx2.cpp plant/lanes_avx512.cpp
                              PROPERTIES SKIP_PRECOMPILE_HEADERS ON)
  # GCC 12 at -O3 sees a false -Warray-bounds in std::string's copy here when
  # the header is precompiled (the same code compiles clean without it)
  set_source_files_properties(paper/presets.cpp PROPERTIES SKIP_PRECOMPILE_HEADERS ON)
endif()
if(CPDIP_FUZZ_BESIDE)
  # coverage for libFuzzer in what the fuzz targets exercise, and only there
  # (the simulation the other tests run stays as fast as the sanitizers let
  # it); without libFuzzer linked, the sanitizer runtime's no-op hooks serve
  set(CPDIP_PARSER_SOURCES io/toml_input.cpp io/schema.cpp io/rig_file.cpp io/scenario_schema.cpp io/scenario_read.cpp
                           io/scenario_resolve.cpp io/scenario_print.cpp model/rig.cpp
                           runtime/protocol.cpp runtime/log.cpp
                           ../firmware/src/protocol.c ../firmware/src/plant.c
                           ../firmware/src/framing.c ../firmware/src/pil.c)
  set_source_files_properties(${CPDIP_PARSER_SOURCES} PROPERTIES
                              COMPILE_OPTIONS -fsanitize=fuzzer-no-link SKIP_PRECOMPILE_HEADERS ON)
endif()
# the firmware's C sources: C99, and none of the C++ precompiled headers
set_target_properties(cpdip PROPERTIES C_STANDARD 99 C_STANDARD_REQUIRED ON C_EXTENSIONS OFF)
set_source_files_properties(../firmware/src/protocol.c ../firmware/src/plant.c
                            ../firmware/src/serve.c ../firmware/src/framing.c ../firmware/src/hal.c
                            ../firmware/src/pil.c ../firmware/src/blake2s.c
                            ../firmware/ports/host/udp.c ../firmware/ports/host/serial.c
                            PROPERTIES SKIP_PRECOMPILE_HEADERS ON)
target_include_directories(cpdip PRIVATE ${PROJECT_SOURCE_DIR}/firmware/ports/host)
target_include_directories(cpdip PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/firmware/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_compile_features(cpdip PUBLIC cxx_std_20)
target_link_libraries(cpdip
  PUBLIC Eigen3::Eigen Threads::Threads
  PRIVATE fmt::fmt tomlplusplus::tomlplusplus Boost::headers LAPACK::LAPACK ${CPDIP_NLOPT_TARGET} Ceres::ceres ${CPDIP_SLEEF_LIBRARY}
          ${CPDIP_IPOPT_LIBRARY} ${CPDIP_MATIO_LIBRARY}
          $<BUILD_INTERFACE:cpdip_warnings>
)
set_target_properties(cpdip PROPERTIES POSITION_INDEPENDENT_CODE ON)

# roa, montecarlo and tune over MPI ranks (reach/mpi.hpp): Open MPI when the
# set-up has installed it (the top CMakeLists finds it); the program and the
# Python module link it. Not installed.
if(NOT CPDIP_FUZZ AND MPI_CXX_FOUND)
  add_library(cpdip_mpi STATIC reach/mpi_executor.cpp)
  set_target_properties(cpdip_mpi PROPERTIES POSITION_INDEPENDENT_CODE ON)
  target_link_libraries(cpdip_mpi PUBLIC cpdip MPI::MPI_CXX PRIVATE cpdip_warnings)
  target_compile_definitions(cpdip_mpi INTERFACE CPDIP_HAVE_MPI=1)
endif()

# The documents both fronts emit, the `cpdip` program and the Python module
# (docs/ARCHITECTURE.md): a simulation's summary, an LQR design, a circuit, a
# fit, as JSON (nlohmann-json) and as text. A library of the build, not
# installed: what it returns is nlohmann::json, which the installed library
# keeps out of its interface.
if(NOT CPDIP_FUZZ)
  # the report page's assets: uPlot from npm (scripts/deps.sh runs `npm ci` in
  # web/) and the page's and the live view's own template, script and styles,
  # embedded in cpdip_docs (the program's report and live view, cpdip.report)
  set(CPDIP_WEB_DIR ${PROJECT_SOURCE_DIR}/web)
  find_file(CPDIP_UPLOT_JS uPlot.iife.min.js PATHS ${CPDIP_WEB_DIR}/node_modules/uplot/dist
            NO_DEFAULT_PATH NO_CACHE)
  find_file(CPDIP_UPLOT_CSS uPlot.min.css PATHS ${CPDIP_WEB_DIR}/node_modules/uplot/dist
            NO_DEFAULT_PATH NO_CACHE)
  if(NOT CPDIP_UPLOT_JS OR NOT CPDIP_UPLOT_CSS)
    message(FATAL_ERROR "uPlot (the report page's charting library) is not in "
            "${CPDIP_WEB_DIR}/node_modules/uplot: run scripts/deps.sh, or `npm ci` in web/")
  endif()
  set(CPDIP_ASSET_FILES ${CPDIP_WEB_DIR}/report.html ${CPDIP_WEB_DIR}/report.js
      ${CPDIP_WEB_DIR}/report.css ${CPDIP_WEB_DIR}/live.html ${CPDIP_WEB_DIR}/live.js
      ${CPDIP_WEB_DIR}/live.css ${CPDIP_UPLOT_JS} ${CPDIP_UPLOT_CSS})
  set(CPDIP_ASSETS "report_html=${CPDIP_WEB_DIR}/report.html|report_js=${CPDIP_WEB_DIR}/report.js|\
report_css=${CPDIP_WEB_DIR}/report.css|live_html=${CPDIP_WEB_DIR}/live.html|\
live_js=${CPDIP_WEB_DIR}/live.js|live_css=${CPDIP_WEB_DIR}/live.css|\
uplot_js=${CPDIP_UPLOT_JS}|uplot_css=${CPDIP_UPLOT_CSS}")
  set(CPDIP_ASSETS_CPP ${CMAKE_CURRENT_BINARY_DIR}/generated/report_assets.cpp)
  # Written when CMake configures (and again whenever one of these files
  # changes: CMake then configures again before it builds), rather than by a
  # build step: Ninja 1.11 ran that step after every library file, and every
  # object of the program waits for the generated sources of its target, so the
  # program's batches could not start before the library was done (the
  # README's first command: a core idle for half a minute at the end).
  # embed.cmake rewrites it only when its text changes.
  execute_process(COMMAND ${CMAKE_COMMAND} "-DASSETS=${CPDIP_ASSETS}" -DOUT=${CPDIP_ASSETS_CPP}
                          -P ${PROJECT_SOURCE_DIR}/cmake/embed.cmake
                  RESULT_VARIABLE cpdip_embed_result)
  if(NOT cpdip_embed_result EQUAL 0)
    message(FATAL_ERROR "cmake/embed.cmake could not write ${CPDIP_ASSETS_CPP}")
  endif()
  set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${CPDIP_ASSET_FILES}
               ${PROJECT_SOURCE_DIR}/cmake/embed.cmake)
  add_library(cpdip_docs STATIC ${CPDIP_ASSETS_CPP} docs/format.cpp docs/simulation.cpp docs/design.cpp
              docs/circuit.cpp docs/identification.cpp docs/reach.cpp docs/run.cpp docs/study.cpp docs/estimator_study.cpp
              docs/reproduce.cpp docs/report.cpp docs/codegen.cpp
              docs/kalman.cpp docs/excite.cpp docs/log_fit.cpp docs/run_record.cpp docs/range_study.cpp)
  set_target_properties(cpdip_docs PROPERTIES POSITION_INDEPENDENT_CODE ON)
  # JSON and text around the library's calls, none of it a hot path: -O1 in
  # Release, as the program's own code (apps/cpdip/CMakeLists.txt), for the
  # README's first command's compile
  if(CMAKE_BUILD_TYPE STREQUAL "Release")
    target_compile_options(cpdip_docs PRIVATE -O1)
  endif()
  # (NLopt: the range study's Subplex, as the swing fit's Nelder-Mead)
  target_link_libraries(cpdip_docs
    PUBLIC cpdip nlohmann_json::nlohmann_json
    PRIVATE fmt::fmt ${CPDIP_NLOPT_TARGET} cpdip_warnings)
endif()
