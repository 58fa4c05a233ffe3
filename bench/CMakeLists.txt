add_executable(cpdip_bench
  bench_main.cpp
  bench_model.cpp
  baseline_plain_c.cpp
)
target_link_libraries(cpdip_bench PRIVATE cpdip::cpdip benchmark::benchmark cpdip_warnings)
