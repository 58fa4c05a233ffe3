add_executable(cpdip_bench
  bench_main.cpp
  bench_model.cpp
  baseline_plain_c.cpp
  bench_lqr.cpp
  bench_sim.cpp
  bench_ident.cpp
  bench_runtime.cpp
  bench_report.cpp
  bench_swingup.cpp
  bench_codegen.cpp
  ${CMAKE_CURRENT_BINARY_DIR}/gen/bench_fig6.c
)
# the generated controller of BM_GeneratedControllerStep: fig6 in double, as
# `cpdip codegen controller` writes it, compiled as C99
add_custom_command(
  OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/gen/bench_fig6.c ${CMAKE_CURRENT_BINARY_DIR}/gen/bench_fig6.h
  COMMAND $<TARGET_FILE:cpdip_cli> codegen controller --preset fig6 --precision double
          --name bench_fig6 --out ${CMAKE_CURRENT_BINARY_DIR}/gen
  DEPENDS cpdip_cli
  VERBATIM)
set_source_files_properties(${CMAKE_CURRENT_BINARY_DIR}/gen/bench_fig6.c PROPERTIES
                            SKIP_PRECOMPILE_HEADERS ON)
target_compile_definitions(cpdip_bench PRIVATE CPDIP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
# SLICOT only as the baseline SB02OD of BM_Care (Debian libslicot-dev)
find_library(SLICOT_LIBRARY NAMES slicot REQUIRED)
# zlib only as the baseline crc32 of BM_Crc32Datagram (Debian zlib1g-dev)
find_package(ZLIB REQUIRED)
target_include_directories(cpdip_bench PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/gen)
set_target_properties(cpdip_bench PROPERTIES C_STANDARD 99 C_EXTENSIONS OFF)
target_link_libraries(cpdip_bench PRIVATE cpdip::cpdip cpdip_docs benchmark::benchmark ${SLICOT_LIBRARY}
                      LAPACK::LAPACK ZLIB::ZLIB cpdip_warnings)
