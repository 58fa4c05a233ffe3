add_executable(cpdip_bench
  bench_main.cpp
  bench_model.cpp
  baseline_plain_c.cpp
  bench_lqr.cpp
  bench_sim.cpp
  bench_ident.cpp
)
target_compile_definitions(cpdip_bench PRIVATE CPDIP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
# SLICOT only as the baseline SB02OD of BM_Care (Debian libslicot-dev)
find_library(SLICOT_LIBRARY NAMES slicot REQUIRED)
target_link_libraries(cpdip_bench PRIVATE cpdip::cpdip benchmark::benchmark ${SLICOT_LIBRARY}
                      LAPACK::LAPACK cpdip_warnings)
