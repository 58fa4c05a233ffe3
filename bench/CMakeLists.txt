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
)
target_compile_definitions(cpdip_bench PRIVATE CPDIP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
# SLICOT only as the baseline SB02OD of BM_Care (Debian libslicot-dev)
find_library(SLICOT_LIBRARY NAMES slicot REQUIRED)
# zlib only as the baseline crc32 of BM_Crc32Datagram (Debian zlib1g-dev)
find_package(ZLIB REQUIRED)
target_link_libraries(cpdip_bench PRIVATE cpdip::cpdip benchmark::benchmark ${SLICOT_LIBRARY}
                      LAPACK::LAPACK ZLIB::ZLIB cpdip_warnings)
